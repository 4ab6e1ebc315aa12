/* rfsea_control.h: generated from templates/control.h.j2 by rfsea-gen 0.1.0.
 * Do not edit: change the topology file and run `rfsea-gen generate rfsea.toml`.
 *
 * Reaction-force-sensing SEA, unlumped model: the motor housing floats on the spring
 * Topology file rfsea.toml, sha256 896713506f6d8ab11a3834d37db044faa7931000bbc518ec727ebc01a0f35df9
 * Sample time 0.001 s (1000.0 Hz).
 *
 * Force and impedance control (Park, Paine & Oh 2017, Section IV, Fig. 12):
 *   F_s   = 141350.0*x_s   controlled (static spring) force [N]
 *   x_l = 0.00012732365673542143*theta_m + 1.0*x_s   load coordinate [m]
 *   outer loop, impedance (38): F_s^r = ref + M_g x_l'' + B_g x_l' + K_g x_l,
 *     derivatives from the filtered differentiator w_d^2/(s + w_d)^2, w_d = 16.162588165873874 Hz;
 *   inner loop: tau = C_ff F_s^r + C_fb (F_s^r - F_s) - d_hat, with the nominal model
 *     P_n(s) = K_n w_n^2/(s^2 + 2 zeta_n w_n s + w_n^2), K_n = -402.6537042613118 N/(N m),
 *     w_n = 10.775058777249248 Hz, zeta_n = 0.06939136336247743;
 *     C_ff = P_n^-1 w_f^2/(s + w_f)^2; C_fb = (k_p + k_d s/(tau_d s + 1))/K_n with
 *     k_p = 3.0, k_d = 0.039307988238314294 s, tau_d = 0.0007385339903107509 s;
 *     disturbance observer d_hat = Q (P_n^-1 F_s - tau), Q = w_q^2/(s + w_q)^2,
 *     w_f = w_q = 21.550117554498495 Hz; discretised by Tustin.
 *
 * Modes (RFSEA_CTL_*):
 *   OPEN        the command is ref itself (a torque, N m);
 *   ZERO_FORCE  F_s^r = ref (normally 0, N): the actuator follows the load;
 *   IMPEDANCE   F_s^r = ref + M_g x_l'' + B_g x_l' + K_g x_l with the gains of init.
 * The paper's impedances (M_g kg, B_g N s/m, K_g N/m):
 *   low: 100.0, 700.0, 2000.0   (RFSEA_CTL_LOW_M_G, _B_G, _K_G)
 *   middle: 100.0, 1000.0, 8000.0   (RFSEA_CTL_MIDDLE_M_G, _B_G, _K_G)
 *   high: 100.0, 3000.0, 100000.0   (RFSEA_CTL_HIGH_M_G, _B_G, _K_G)
 * An impedance must be checked for closed-loop stability before use
 * (rfsea-gen simulate --impedance does; the paper's three are stable).
 *
 * Use:
 *   #define RFSEA_REAL float      (optional, before the first include; float or double)
 *   #include "rfsea_observer.h"   (optional; include it first when using both)
 *   #include "rfsea_control.h"
 *   rfsea_ctl_t ctl;
 *   rfsea_ctl_init(&ctl, RFSEA_CTL_IMPEDANCE, RFSEA_CTL_LOW_M_G, RFSEA_CTL_LOW_B_G, RFSEA_CTL_LOW_K_G);
 *   every 0.001 s, with the samples of this period:
 *     tau_m = rfsea_ctl_step(&ctl, ref, theta_m, x_s);   (hold it over the period)
 *
 *   rfsea_ctl_rest_from(&ctl, theta_m, x_s);   (optional, after init: start at rest at the samples)
 *
 * Faults (status flags, they stay set until the next init):
 *   RFSEA_CTL_STATUS_INVALID  a non-finite ref or sample;
 *   RFSEA_CTL_STATUS_RANGE    a finite sample beyond its sensor's limit
 *                            (RFSEA_LIMIT_THETA_M, RFSEA_LIMIT_X_S),
 *                            or (but in OPEN mode) a ref beyond RFSEA_CTL_REF_LIMIT,
 *                            the largest force the sensors can show;
 *     either way the state is kept and the last command is returned;
 *   RFSEA_CTL_STATUS_STATE    the state or the command became non-finite (an
 *     absurd ref): the controller restarts at rest at the current samples
 *     (rfsea_ctl_rest_from) and returns the last command.
 * The command is finite whatever the arguments.
 *
 * Verified with cc -std=c99 -O2 -Wall -Wextra -Wpedantic -Werror -Wshadow
 * -Wconversion -Wdouble-promotion, as C and as C++, in double and float.
 *
 * Portability: C99 and C++ (RFSEA_INLINE is static inline), and C90
 * compilers such as Keil ARMCC 5 (RFSEA_INLINE falls back to static
 * __inline; define it before the first include to choose another). The status
 * word is uint_least8_t (<stdint.h>), the flags u-suffixed constants that fit it.
 *
 * MISRA C:2012 (cppcheck's misra addon, this header alone, float and double):
 * no mandatory and no required finding; advisory ones remain (12.1 operator
 * precedence, 15.5 several returns, 2.5 unused macros, 20.10 the ## of
 * RFSEA_LIT).
 * MISRA C:2012 deviations:
 *   Rule 5.6 (required): the typedef rfsea_real is written in both
 *     rfsea_observer.h and rfsea_control.h under one guard, so that
 *     either header stands alone; a project that includes them in different
 *     translation units sees two identical definitions of one type.
 */
#ifndef RFSEA_CONTROL_H
#define RFSEA_CONTROL_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#ifndef RFSEA_REAL_DEFINED
#define RFSEA_REAL_DEFINED
/* The non-finite and range guards need IEEE arithmetic: -ffast-math (or
   -ffinite-math-only) lets the compiler assume every value is finite and
   remove them. */
#if defined(__FAST_MATH__) || (defined(__FINITE_MATH_ONLY__) && __FINITE_MATH_ONLY__)
#error "rfsea: do not build this header with -ffast-math or -ffinite-math-only: its fault guards need IEEE arithmetic"
#endif
#ifndef RFSEA_REAL
#define RFSEA_REAL double
#endif
/* The storage class of every function: define it before the include to
   override it. A C90 compiler (Keil ARMCC 5 and the like) has no inline, but
   __inline. */
#ifndef RFSEA_INLINE
#if defined(__cplusplus) || (defined(__STDC_VERSION__) && __STDC_VERSION__ >= 199901L)
#define RFSEA_INLINE static inline
#else
#define RFSEA_INLINE static __inline
#endif
#endif
typedef RFSEA_REAL rfsea_real;

/* Constants carry an f suffix in a float build, so nothing promotes to double. */
#define RFSEA_CAT_(a, b) a##b
#define RFSEA_CAT(a, b) RFSEA_CAT_(a, b)
#define RFSEA_KIND_float 1
#define RFSEA_KIND_double 2
#if RFSEA_CAT(RFSEA_KIND_, RFSEA_REAL) == 1
#define RFSEA_LIT(d, s) RFSEA_CAT(s, f)
#elif RFSEA_CAT(RFSEA_KIND_, RFSEA_REAL) == 2
#define RFSEA_LIT(d, s) d
#else
#error "RFSEA_REAL must be float or double"
#endif
/* true for finite values, false for NaN and infinities (IEEE arithmetic) */
#define RFSEA_FINITE(v) ((v) - (v) == (v) - (v))
/* the largest |value| each sensor reports; a sample beyond it is a measurement fault */
#define RFSEA_LIMIT_THETA_M RFSEA_LIT(674651.8852261009, 6.746519e+05)  /* theta_m [rad] */
#define RFSEA_LIMIT_X_S RFSEA_LIT(2621.44, 2.62144e+03)  /* x_s [m] */
#endif

#define RFSEA_CTL_OPEN 0u
#define RFSEA_CTL_ZERO_FORCE 1u
#define RFSEA_CTL_IMPEDANCE 2u
#define RFSEA_CTL_STATUS_INVALID 1u
#define RFSEA_CTL_STATUS_MODE 2u
#define RFSEA_CTL_STATUS_RANGE 4u
#define RFSEA_CTL_STATUS_STATE 8u
#define RFSEA_CTL_REF_LIMIT RFSEA_LIT(370540544.0, 3.7054054e+08)  /* N: |141350.0*x_s| at the sensor limits */
#define RFSEA_CTL_LOW_M_G RFSEA_LIT(100.0, 100.0)
#define RFSEA_CTL_LOW_B_G RFSEA_LIT(700.0, 700.0)
#define RFSEA_CTL_LOW_K_G RFSEA_LIT(2000.0, 2000.0)
#define RFSEA_CTL_MIDDLE_M_G RFSEA_LIT(100.0, 100.0)
#define RFSEA_CTL_MIDDLE_B_G RFSEA_LIT(1000.0, 1000.0)
#define RFSEA_CTL_MIDDLE_K_G RFSEA_LIT(8000.0, 8000.0)
#define RFSEA_CTL_HIGH_M_G RFSEA_LIT(100.0, 100.0)
#define RFSEA_CTL_HIGH_B_G RFSEA_LIT(3000.0, 3000.0)
#define RFSEA_CTL_HIGH_K_G RFSEA_LIT(100000.0, 100000.0)

typedef struct {
    rfsea_real zi[2];   /* filtered differentiator */
    rfsea_real zc[7];   /* inner force loop (C_ff, C_fb, disturbance observer) */
    rfsea_real M_g;
    rfsea_real B_g;
    rfsea_real K_g;
    rfsea_real tau;     /* last command */
    unsigned int mode;
    uint_least8_t status;
} rfsea_ctl_t;

/* mode: RFSEA_CTL_OPEN, _ZERO_FORCE or _IMPEDANCE; the gains are used in IMPEDANCE
 * mode only. An unknown mode falls back to OPEN and sets RFSEA_CTL_STATUS_MODE. */
RFSEA_INLINE void rfsea_ctl_init(rfsea_ctl_t *ctl, unsigned int mode, rfsea_real M_g,
                                 rfsea_real B_g, rfsea_real K_g)
{
    ctl->zi[0] = RFSEA_LIT(0.0, 0.0);
    ctl->zi[1] = RFSEA_LIT(0.0, 0.0);
    ctl->zc[0] = RFSEA_LIT(0.0, 0.0);
    ctl->zc[1] = RFSEA_LIT(0.0, 0.0);
    ctl->zc[2] = RFSEA_LIT(0.0, 0.0);
    ctl->zc[3] = RFSEA_LIT(0.0, 0.0);
    ctl->zc[4] = RFSEA_LIT(0.0, 0.0);
    ctl->zc[5] = RFSEA_LIT(0.0, 0.0);
    ctl->zc[6] = RFSEA_LIT(0.0, 0.0);
    ctl->M_g = (mode == RFSEA_CTL_IMPEDANCE) ? M_g : RFSEA_LIT(0.0, 0.0);
    ctl->B_g = (mode == RFSEA_CTL_IMPEDANCE) ? B_g : RFSEA_LIT(0.0, 0.0);
    ctl->K_g = (mode == RFSEA_CTL_IMPEDANCE) ? K_g : RFSEA_LIT(0.0, 0.0);
    ctl->tau = RFSEA_LIT(0.0, 0.0);
    ctl->status = 0u;
    ctl->mode = mode;
    if (mode > RFSEA_CTL_IMPEDANCE) {
        ctl->mode = RFSEA_CTL_OPEN;
        ctl->status = RFSEA_CTL_STATUS_MODE;
    }
}

/* Put the filters at rest at the samples y (mode, gains, command and status
 * kept): the differentiator at the load position, the force loop at its rest
 * with the measured force as reference. Samples that are not finite or beyond
 * their limits change nothing but the status. */
RFSEA_INLINE void rfsea_ctl_rest_from(rfsea_ctl_t *ctl, rfsea_real theta_m, rfsea_real x_s)
{
    if (!(theta_m <= RFSEA_LIMIT_THETA_M && theta_m >= -RFSEA_LIMIT_THETA_M && x_s <= RFSEA_LIMIT_X_S && x_s >= -RFSEA_LIMIT_X_S)) {
        ctl->status |= (RFSEA_FINITE(theta_m) && RFSEA_FINITE(x_s)) ? RFSEA_CTL_STATUS_RANGE : RFSEA_CTL_STATUS_INVALID;
        return;
    }
    {
        const rfsea_real x_l_ = RFSEA_LIT(0.00012732365673542143, 1.2732366e-04) * theta_m + x_s;
        ctl->zi[0] = RFSEA_LIT(1.0000000000000004, 1.0) * x_l_;
        ctl->zi[1] = RFSEA_LIT(0.0, 0.0);
        ctl->zc[0] = RFSEA_LIT(7.709687749224268, 7.7096877) * x_s;
        ctl->zc[1] = RFSEA_LIT(0.0, 0.0);
        ctl->zc[2] = RFSEA_LIT(0.0, 0.0);
        ctl->zc[3] = RFSEA_LIT(7.709687749224424, 7.7096877) * x_s;
        ctl->zc[4] = RFSEA_LIT(0.0, 0.0);
        ctl->zc[5] = RFSEA_LIT(0.0, 0.0);
        ctl->zc[6] = RFSEA_LIT(0.0, 0.0);
        (void)x_l_;
    }
}

/* One sample: ref (torque in OPEN mode, spring-force reference offset otherwise)
 * and the samples y[k]; returns the command tau_m[k] [N*m]. */
RFSEA_INLINE rfsea_real rfsea_ctl_step(rfsea_ctl_t *ctl, rfsea_real ref, rfsea_real theta_m, rfsea_real x_s)
{
    if (!(RFSEA_FINITE(ref) && theta_m <= RFSEA_LIMIT_THETA_M && theta_m >= -RFSEA_LIMIT_THETA_M && x_s <= RFSEA_LIMIT_X_S && x_s >= -RFSEA_LIMIT_X_S)) {
        ctl->status |= (RFSEA_FINITE(ref) && RFSEA_FINITE(theta_m) && RFSEA_FINITE(x_s)) ? RFSEA_CTL_STATUS_RANGE : RFSEA_CTL_STATUS_INVALID;
        return ctl->tau;
    }
    if (ctl->mode == RFSEA_CTL_OPEN) {
        ctl->tau = ref;
        return ref;
    }
    if (!(ref <= RFSEA_CTL_REF_LIMIT && ref >= -RFSEA_CTL_REF_LIMIT)) {
        ctl->status |= RFSEA_CTL_STATUS_RANGE;
        return ctl->tau;
    }
    {
        const rfsea_real x_l_ = RFSEA_LIT(0.00012732365673542143, 1.2732366e-04) * theta_m + x_s;
        const rfsea_real d0_ = x_l_;
        const rfsea_real d1_ = -RFSEA_LIT(4.670152298059595, 4.670152) * ctl->zi[0] + RFSEA_LIT(0.9056898248631068, 9.0568984e-01) * ctl->zi[1] + RFSEA_LIT(4.670152298059595, 4.670152) * x_l_;
        const rfsea_real d2_ = -RFSEA_LIT(9340.30459611919, 9.340305e+03) * ctl->zi[0] - RFSEA_LIT(188.62035027378653, 1.8862035e+02) * ctl->zi[1] + RFSEA_LIT(9340.30459611919, 9.340305e+03) * x_l_;
        const rfsea_real F_r_ = ref + ctl->K_g * d0_ + ctl->B_g * d1_ + ctl->M_g * d2_;
        const rfsea_real tau_ = RFSEA_LIT(115.63259408731335, 1.1563259e+02) * ctl->zc[0] + RFSEA_LIT(2.347342548404129, 2.3473425) * ctl->zc[1] + RFSEA_LIT(107.1569585010129, 1.0715696e+02) * ctl->zc[2] - RFSEA_LIT(115.63259408731334, 1.1563259e+02) * ctl->zc[3] - RFSEA_LIT(2.3473425484041295, 2.3473425) * ctl->zc[4] + RFSEA_LIT(18334.07585335978, 1.8334076e+04) * ctl->zc[5] + RFSEA_LIT(8.07381594252601, 8.073816) * ctl->zc[6] - RFSEA_LIT(0.09542023076930001, 9.5420234e-02) * F_r_ + RFSEA_LIT(13487.649619240558, 1.3487649e+04) * x_s;
        const rfsea_real i0_ = RFSEA_LIT(0.9953298477019402, 9.9532986e-01) * ctl->zi[0] + RFSEA_LIT(0.0009056898248631312, 9.0568984e-04) * ctl->zi[1] + RFSEA_LIT(0.004670152298059802, 4.6701524e-03) * x_l_;
        const rfsea_real i1_ = -RFSEA_LIT(9.34030459611919, 9.340304) * ctl->zi[0] + RFSEA_LIT(0.8113796497262137, 8.113797e-01) * ctl->zi[1] + RFSEA_LIT(9.34030459611919, 9.340304) * x_l_;
        const rfsea_real c0_ = RFSEA_LIT(0.9919586462624765, 9.919586e-01) * ctl->zc[0] + RFSEA_LIT(0.0008772030618657787, 8.7720307e-04) * ctl->zc[1] + RFSEA_LIT(4.386015309328962e-07, 4.3860152e-07) * F_r_;
        const rfsea_real c1_ = -RFSEA_LIT(16.082707475046515, 1.6082708e+01) * ctl->zc[0] + RFSEA_LIT(0.7544061237315439, 7.544061e-01) * ctl->zc[1] + RFSEA_LIT(0.000877203061865772, 8.7720307e-04) * F_r_;
        const rfsea_real c2_ = RFSEA_LIT(0.19259381831814099, 1.9259381e-01) * ctl->zc[2] + RFSEA_LIT(0.0005962969091590706, 5.962969e-04) * F_r_ - RFSEA_LIT(84.28656810963463, 8.428657e+01) * x_s;
        const rfsea_real c3_ = RFSEA_LIT(0.9919586462624764, 9.919586e-01) * ctl->zc[3] + RFSEA_LIT(0.0008772030618657819, 8.7720307e-04) * ctl->zc[4] + RFSEA_LIT(0.06199632639736309, 6.1996326e-02) * x_s;
        const rfsea_real c4_ = -RFSEA_LIT(16.082707475046515, 1.6082708e+01) * ctl->zc[3] + RFSEA_LIT(0.7544061237315439, 7.544061e-01) * ctl->zc[4] + RFSEA_LIT(123.99265279472687, 1.2399265e+02) * x_s;
        const rfsea_real c5_ = RFSEA_LIT(5.0716632792436614e-05, 5.0716633e-05) * ctl->zc[0] + RFSEA_LIT(1.029548035353953e-06, 1.029548e-06) * ctl->zc[1] + RFSEA_LIT(4.6999206048655983e-05, 4.6999205e-05) * ctl->zc[2] - RFSEA_LIT(5.0716632792436614e-05, 5.0716633e-05) * ctl->zc[3] - RFSEA_LIT(1.029548035353953e-06, 1.029548e-06) * ctl->zc[4] + ctl->zc[5] + RFSEA_LIT(0.0008807442498986343, 8.8074425e-04) * ctl->zc[6] - RFSEA_LIT(4.185145929738426e-08, 4.185146e-08) * F_r_ + RFSEA_LIT(0.005915703771685265, 5.9157037e-03) * x_s;
        const rfsea_real c6_ = RFSEA_LIT(0.10143326558487323, 1.0143326e-01) * ctl->zc[0] + RFSEA_LIT(0.002059096070707906, 2.059096e-03) * ctl->zc[1] + RFSEA_LIT(0.09399841209731197, 9.399841e-02) * ctl->zc[2] - RFSEA_LIT(0.10143326558487323, 1.0143326e-01) * ctl->zc[3] - RFSEA_LIT(0.002059096070707906, 2.059096e-03) * ctl->zc[4] + RFSEA_LIT(0.7614884997972684, 7.614885e-01) * ctl->zc[6] - RFSEA_LIT(8.370291859476852e-05, 8.370292e-05) * F_r_ + RFSEA_LIT(11.83140754337053, 1.1831408e+01) * x_s;
        /* one test: the sum is finite only if every term is (an overflow fails too) */
        const rfsea_real all_ = tau_ + i0_ + i1_ + c0_ + c1_ + c2_ + c3_ + c4_ + c5_ + c6_;
        if (!RFSEA_FINITE(all_)) {
            ctl->status |= RFSEA_CTL_STATUS_STATE;
            rfsea_ctl_rest_from(ctl, theta_m, x_s);
            return ctl->tau;
        }
        ctl->zi[0] = i0_;
        ctl->zi[1] = i1_;
        ctl->zc[0] = c0_;
        ctl->zc[1] = c1_;
        ctl->zc[2] = c2_;
        ctl->zc[3] = c3_;
        ctl->zc[4] = c4_;
        ctl->zc[5] = c5_;
        ctl->zc[6] = c6_;
        ctl->tau = tau_;
        return tau_;
    }
}

#ifdef __cplusplus
}
#endif

#endif /* RFSEA_CONTROL_H */
