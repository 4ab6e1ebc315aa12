/* fsea_control.h: generated from templates/control.h.j2 by rfsea-gen 0.1.0.
 * Do not edit: change the topology file and run `rfsea-gen generate fsea.toml`.
 *
 * Force-sensing SEA: grounded stator, spring between the screw nut and the load
 * Topology file fsea.toml, sha256 b93922aeaa9d8017396d2775abad017770c028cb0a57a303926e159f24513947
 * Sample time 0.001 s (1000.0 Hz).
 *
 * Force and impedance control (Park, Paine & Oh 2017, Section IV, Fig. 12):
 *   F_s   = -1.367634656782371e-11*theta_m + 141350.0*x_s   controlled (static spring) force [N]
 *   x_l = 0.0001273236567353246*theta_m + 1.0*x_s   load coordinate [m]
 *   outer loop, impedance (38): F_s^r = ref + M_g x_l'' + B_g x_l' + K_g x_l,
 *     derivatives from the filtered differentiator w_d^2/(s + w_d)^2, w_d = 9.175511783804149 Hz;
 *   inner loop: tau = C_ff F_s^r + C_fb (F_s^r - F_s) - d_hat, with the nominal model
 *     P_n(s) = K_n w_n^2/(s^2 + 2 zeta_n w_n s + w_n^2), K_n = -402.6576425152598 N/(N m),
 *     w_n = 13.10787397686307 Hz, zeta_n = 0.06110823284691106;
 *     C_ff = P_n^-1 w_f^2/(s + w_f)^2; C_fb = (k_p + k_d s/(tau_d s + 1))/K_n with
 *     k_p = 3.0, k_d = 0.03251347142695879 s, tau_d = 0.0006070967090957024 s;
 *     disturbance observer d_hat = Q (P_n^-1 F_s - tau), Q = w_q^2/(s + w_q)^2,
 *     w_f = w_q = 26.21574795372614 Hz; discretised by Tustin.
 *
 * Modes (FSEA_CTL_*):
 *   OPEN        the command is ref itself (a torque, N m);
 *   ZERO_FORCE  F_s^r = ref (normally 0, N): the actuator follows the load;
 *   IMPEDANCE   F_s^r = ref + M_g x_l'' + B_g x_l' + K_g x_l with the gains of init.
 * The paper's impedances (M_g kg, B_g N s/m, K_g N/m):
 *   low: 100.0, 700.0, 2000.0   (FSEA_CTL_LOW_M_G, _B_G, _K_G)
 *   middle: 100.0, 1000.0, 8000.0   (FSEA_CTL_MIDDLE_M_G, _B_G, _K_G)
 *   high: 100.0, 3000.0, 100000.0   (FSEA_CTL_HIGH_M_G, _B_G, _K_G)
 * An impedance must be checked for closed-loop stability before use
 * (rfsea-gen simulate --impedance does; the paper's three are stable).
 *
 * Use:
 *   #define FSEA_REAL float      (optional, before the first include; float or double)
 *   #include "fsea_observer.h"   (optional; include it first when using both)
 *   #include "fsea_control.h"
 *   fsea_ctl_t ctl;
 *   fsea_ctl_init(&ctl, FSEA_CTL_IMPEDANCE, FSEA_CTL_LOW_M_G, FSEA_CTL_LOW_B_G, FSEA_CTL_LOW_K_G);
 *   every 0.001 s, with the samples of this period:
 *     tau_m = fsea_ctl_step(&ctl, ref, theta_m, x_s);   (hold it over the period)
 *
 *   fsea_ctl_rest_from(&ctl, theta_m, x_s);   (optional, after init: start at rest at the samples)
 *
 * Faults (status flags, they stay set until the next init):
 *   FSEA_CTL_STATUS_INVALID  a non-finite ref or sample;
 *   FSEA_CTL_STATUS_RANGE    a finite sample beyond its sensor's limit
 *                            (FSEA_LIMIT_THETA_M, FSEA_LIMIT_X_S),
 *                            or (but in OPEN mode) a ref beyond FSEA_CTL_REF_LIMIT,
 *                            the largest force the sensors can show;
 *     either way the state is kept and the last command is returned;
 *   FSEA_CTL_STATUS_STATE    the state or the command became non-finite (an
 *     absurd ref): the controller restarts at rest at the current samples
 *     (fsea_ctl_rest_from) and returns the last command.
 * The command is finite whatever the arguments.
 *
 * Verified with cc -std=c99 -O2 -Wall -Wextra -Wpedantic -Werror -Wshadow
 * -Wconversion -Wdouble-promotion, as C and as C++, in double and float.
 *
 * Portability: C99 and C++ (FSEA_INLINE is static inline), and C90
 * compilers such as Keil ARMCC 5 (FSEA_INLINE falls back to static
 * __inline; define it before the first include to choose another). The status
 * word is uint_least8_t (<stdint.h>), the flags u-suffixed constants that fit it.
 *
 * MISRA C:2012 (cppcheck's misra addon, this header alone, float and double):
 * no mandatory and no required finding; advisory ones remain (12.1 operator
 * precedence, 15.5 several returns, 2.5 unused macros, 20.10 the ## of
 * FSEA_LIT).
 * MISRA C:2012 deviations:
 *   Rule 5.6 (required): the typedef fsea_real is written in both
 *     fsea_observer.h and fsea_control.h under one guard, so that
 *     either header stands alone; a project that includes them in different
 *     translation units sees two identical definitions of one type.
 */
#ifndef FSEA_CONTROL_H
#define FSEA_CONTROL_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#ifndef FSEA_REAL_DEFINED
#define FSEA_REAL_DEFINED
/* The non-finite and range guards need IEEE arithmetic: -ffast-math (or
   -ffinite-math-only) lets the compiler assume every value is finite and
   remove them. */
#if defined(__FAST_MATH__) || (defined(__FINITE_MATH_ONLY__) && __FINITE_MATH_ONLY__)
#error "fsea: do not build this header with -ffast-math or -ffinite-math-only: its fault guards need IEEE arithmetic"
#endif
#ifndef FSEA_REAL
#define FSEA_REAL double
#endif
/* The storage class of every function: define it before the include to
   override it. A C90 compiler (Keil ARMCC 5 and the like) has no inline, but
   __inline. */
#ifndef FSEA_INLINE
#if defined(__cplusplus) || (defined(__STDC_VERSION__) && __STDC_VERSION__ >= 199901L)
#define FSEA_INLINE static inline
#else
#define FSEA_INLINE static __inline
#endif
#endif
typedef FSEA_REAL fsea_real;

/* Constants carry an f suffix in a float build, so nothing promotes to double. */
#define FSEA_CAT_(a, b) a##b
#define FSEA_CAT(a, b) FSEA_CAT_(a, b)
#define FSEA_KIND_float 1
#define FSEA_KIND_double 2
#if FSEA_CAT(FSEA_KIND_, FSEA_REAL) == 1
#define FSEA_LIT(d, s) FSEA_CAT(s, f)
#elif FSEA_CAT(FSEA_KIND_, FSEA_REAL) == 2
#define FSEA_LIT(d, s) d
#else
#error "FSEA_REAL must be float or double"
#endif
/* true for finite values, false for NaN and infinities (IEEE arithmetic) */
#define FSEA_FINITE(v) ((v) - (v) == (v) - (v))
/* the largest |value| each sensor reports; a sample beyond it is a measurement fault */
#define FSEA_LIMIT_THETA_M FSEA_LIT(674651.8852261009, 6.746519e+05)  /* theta_m [rad] */
#define FSEA_LIMIT_X_S FSEA_LIT(2621.44, 2.62144e+03)  /* x_s [m] */
#endif

#define FSEA_CTL_OPEN 0u
#define FSEA_CTL_ZERO_FORCE 1u
#define FSEA_CTL_IMPEDANCE 2u
#define FSEA_CTL_STATUS_INVALID 1u
#define FSEA_CTL_STATUS_MODE 2u
#define FSEA_CTL_STATUS_RANGE 4u
#define FSEA_CTL_STATUS_STATE 8u
#define FSEA_CTL_REF_LIMIT FSEA_LIT(370540544.00000924, 3.7054054e+08)  /* N: |-1.367634656782371e-11*theta_m + 141350.0*x_s| at the sensor limits */
#define FSEA_CTL_LOW_M_G FSEA_LIT(100.0, 100.0)
#define FSEA_CTL_LOW_B_G FSEA_LIT(700.0, 700.0)
#define FSEA_CTL_LOW_K_G FSEA_LIT(2000.0, 2000.0)
#define FSEA_CTL_MIDDLE_M_G FSEA_LIT(100.0, 100.0)
#define FSEA_CTL_MIDDLE_B_G FSEA_LIT(1000.0, 1000.0)
#define FSEA_CTL_MIDDLE_K_G FSEA_LIT(8000.0, 8000.0)
#define FSEA_CTL_HIGH_M_G FSEA_LIT(100.0, 100.0)
#define FSEA_CTL_HIGH_B_G FSEA_LIT(3000.0, 3000.0)
#define FSEA_CTL_HIGH_K_G FSEA_LIT(100000.0, 100000.0)

typedef struct {
    fsea_real zi[2];   /* filtered differentiator */
    fsea_real zc[7];   /* inner force loop (C_ff, C_fb, disturbance observer) */
    fsea_real M_g;
    fsea_real B_g;
    fsea_real K_g;
    fsea_real tau;     /* last command */
    unsigned int mode;
    uint_least8_t status;
} fsea_ctl_t;

/* mode: FSEA_CTL_OPEN, _ZERO_FORCE or _IMPEDANCE; the gains are used in IMPEDANCE
 * mode only. An unknown mode falls back to OPEN and sets FSEA_CTL_STATUS_MODE. */
FSEA_INLINE void fsea_ctl_init(fsea_ctl_t *ctl, unsigned int mode, fsea_real M_g,
                                 fsea_real B_g, fsea_real K_g)
{
    ctl->zi[0] = FSEA_LIT(0.0, 0.0);
    ctl->zi[1] = FSEA_LIT(0.0, 0.0);
    ctl->zc[0] = FSEA_LIT(0.0, 0.0);
    ctl->zc[1] = FSEA_LIT(0.0, 0.0);
    ctl->zc[2] = FSEA_LIT(0.0, 0.0);
    ctl->zc[3] = FSEA_LIT(0.0, 0.0);
    ctl->zc[4] = FSEA_LIT(0.0, 0.0);
    ctl->zc[5] = FSEA_LIT(0.0, 0.0);
    ctl->zc[6] = FSEA_LIT(0.0, 0.0);
    ctl->M_g = (mode == FSEA_CTL_IMPEDANCE) ? M_g : FSEA_LIT(0.0, 0.0);
    ctl->B_g = (mode == FSEA_CTL_IMPEDANCE) ? B_g : FSEA_LIT(0.0, 0.0);
    ctl->K_g = (mode == FSEA_CTL_IMPEDANCE) ? K_g : FSEA_LIT(0.0, 0.0);
    ctl->tau = FSEA_LIT(0.0, 0.0);
    ctl->status = 0u;
    ctl->mode = mode;
    if (mode > FSEA_CTL_IMPEDANCE) {
        ctl->mode = FSEA_CTL_OPEN;
        ctl->status = FSEA_CTL_STATUS_MODE;
    }
}

/* Put the filters at rest at the samples y (mode, gains, command and status
 * kept): the differentiator at the load position, the force loop at its rest
 * with the measured force as reference. Samples that are not finite or beyond
 * their limits change nothing but the status. */
FSEA_INLINE void fsea_ctl_rest_from(fsea_ctl_t *ctl, fsea_real theta_m, fsea_real x_s)
{
    if (!(theta_m <= FSEA_LIMIT_THETA_M && theta_m >= -FSEA_LIMIT_THETA_M && x_s <= FSEA_LIMIT_X_S && x_s >= -FSEA_LIMIT_X_S)) {
        ctl->status |= (FSEA_FINITE(theta_m) && FSEA_FINITE(x_s)) ? FSEA_CTL_STATUS_RANGE : FSEA_CTL_STATUS_INVALID;
        return;
    }
    {
        const fsea_real x_l_ = FSEA_LIT(0.0001273236567353246, 1.2732366e-04) * theta_m + x_s;
        ctl->zi[0] = FSEA_LIT(1.0000000000000004, 1.0) * x_l_;
        ctl->zi[1] = FSEA_LIT(0.0, 0.0);
        ctl->zc[0] = FSEA_LIT(5.2096862646443, 5.2096863) * x_s;
        ctl->zc[1] = FSEA_LIT(0.0, 0.0);
        ctl->zc[2] = FSEA_LIT(0.0, 0.0);
        ctl->zc[3] = FSEA_LIT(5.2096862646439694, 5.2096863) * x_s;
        ctl->zc[4] = FSEA_LIT(0.0, 0.0);
        ctl->zc[5] = FSEA_LIT(0.0, 0.0);
        ctl->zc[6] = FSEA_LIT(0.0, 0.0);
        (void)x_l_;
    }
}

/* One sample: ref (torque in OPEN mode, spring-force reference offset otherwise)
 * and the samples y[k]; returns the command tau_m[k] [N*m]. */
FSEA_INLINE fsea_real fsea_ctl_step(fsea_ctl_t *ctl, fsea_real ref, fsea_real theta_m, fsea_real x_s)
{
    if (!(FSEA_FINITE(ref) && theta_m <= FSEA_LIMIT_THETA_M && theta_m >= -FSEA_LIMIT_THETA_M && x_s <= FSEA_LIMIT_X_S && x_s >= -FSEA_LIMIT_X_S)) {
        ctl->status |= (FSEA_FINITE(ref) && FSEA_FINITE(theta_m) && FSEA_FINITE(x_s)) ? FSEA_CTL_STATUS_RANGE : FSEA_CTL_STATUS_INVALID;
        return ctl->tau;
    }
    if (ctl->mode == FSEA_CTL_OPEN) {
        ctl->tau = ref;
        return ref;
    }
    if (!(ref <= FSEA_CTL_REF_LIMIT && ref >= -FSEA_CTL_REF_LIMIT)) {
        ctl->status |= FSEA_CTL_STATUS_RANGE;
        return ctl->tau;
    }
    {
        const fsea_real x_l_ = FSEA_LIT(0.0001273236567353246, 1.2732366e-04) * theta_m + x_s;
        const fsea_real d0_ = x_l_;
        const fsea_real d1_ = -FSEA_LIT(1.5700255127205525, 1.5700256) * ctl->zi[0] + FSEA_LIT(0.9447488545597005, 9.447489e-01) * ctl->zi[1] + FSEA_LIT(1.5700255127205525, 1.5700256) * x_l_;
        const fsea_real d2_ = -FSEA_LIT(3140.0510254411042, 3.140051e+03) * ctl->zi[0] - FSEA_LIT(110.50229088059925, 1.1050229e+02) * ctl->zi[1] + FSEA_LIT(3140.0510254411042, 3.140051e+03) * x_l_;
        const fsea_real F_r_ = ref + ctl->K_g * d0_ + ctl->B_g * d1_ + ctl->M_g * d2_;
        const fsea_real tau_ = FSEA_LIT(165.1947632336051, 1.6519476e+02) * ctl->zc[0] + FSEA_LIT(2.810727686313664, 2.8107276) * ctl->zc[1] + FSEA_LIT(120.83864471127265, 1.20838646e+02) * ctl->zc[2] - FSEA_LIT(165.1947632336051, 1.6519476e+02) * ctl->zc[3] - FSEA_LIT(2.810727686313664, 2.8107276) * ctl->zc[4] + FSEA_LIT(27132.15207589097, 2.7132152e+04) * ctl->zc[5] + FSEA_LIT(11.64751583770145, 1.1647516e+01) * ctl->zc[6] - FSEA_LIT(0.0894411183500548, 8.944112e-02) * F_r_ - FSEA_LIT(1.2232277319690867e-12, 1.2232277e-12) * theta_m + FSEA_LIT(12642.502078780248, 1.2642502e+04) * x_s;
        const fsea_real i0_ = FSEA_LIT(0.9984299744872797, 9.9842995e-01) * ctl->zi[0] + FSEA_LIT(0.0009447488545596548, 9.4474887e-04) * ctl->zi[1] + FSEA_LIT(0.0015700255127203554, 1.5700255e-03) * x_l_;
        const fsea_real i1_ = -FSEA_LIT(3.140051025441105, 3.1400511) * ctl->zi[0] + FSEA_LIT(0.8894977091194007, 8.894977e-01) * ctl->zi[1] + FSEA_LIT(3.140051025441105, 3.1400511) * x_l_;
        const fsea_real c0_ = FSEA_LIT(0.9884199237232163, 9.8841995e-01) * ctl->zc[0] + FSEA_LIT(0.0008536054378873594, 8.5360545e-04) * ctl->zc[1] + FSEA_LIT(4.268027189436797e-07, 4.2680273e-07) * F_r_;
        const fsea_real c1_ = -FSEA_LIT(23.160152553567272, 2.3160152e+01) * ctl->zc[0] + FSEA_LIT(0.707210875774714, 7.072109e-01) * ctl->zc[1] + FSEA_LIT(0.000853605437887357, 8.5360545e-04) * F_r_;
        const fsea_real c2_ = FSEA_LIT(0.09673654362425219, 9.673654e-02) * ctl->zc[2] + FSEA_LIT(0.0005483682718121261, 5.4836826e-04) * F_r_ + FSEA_LIT(7.499674532101191e-15, 7.499675e-15) * theta_m - FSEA_LIT(77.51185522064402, 7.7511856e+01) * x_s;
        const fsea_real c3_ = FSEA_LIT(0.9884199237232163, 9.8841995e-01) * ctl->zc[3] + FSEA_LIT(0.0008536054378873618, 8.5360545e-04) * ctl->zc[4] - FSEA_LIT(5.837101900363411e-18, 5.8371017e-18) * theta_m + FSEA_LIT(0.06032856432269047, 6.0328566e-02) * x_s;
        const fsea_real c4_ = -FSEA_LIT(23.160152553567272, 2.3160152e+01) * ctl->zc[3] + FSEA_LIT(0.707210875774714, 7.072109e-01) * ctl->zc[4] - FSEA_LIT(1.167420380072641e-14, 1.1674204e-14) * theta_m + FSEA_LIT(120.65712864537791, 1.2065713e+02) * x_s;
        const fsea_real c5_ = FSEA_LIT(7.050557410335987e-05, 7.050557e-05) * ctl->zc[0] + FSEA_LIT(1.1996262187289465e-06, 1.1996262e-06) * ctl->zc[1] + FSEA_LIT(5.1574262116240325e-05, 5.157426e-05) * ctl->zc[2] - FSEA_LIT(7.050557410335987e-05, 7.050557e-05) * ctl->zc[3] - FSEA_LIT(1.1996262187289465e-06, 1.1996262e-06) * ctl->zc[4] + ctl->zc[5] + FSEA_LIT(0.0008585766293158275, 8.585766e-04) * ctl->zc[6] - FSEA_LIT(3.817371249716673e-08, 3.8173713e-08) * F_r_ - FSEA_LIT(5.220769218917154e-19, 5.220769e-19) * theta_m + FSEA_LIT(0.0053958542614745185, 5.3958544e-03) * x_s;
        const fsea_real c6_ = FSEA_LIT(0.14101114820671973, 1.4101115e-01) * ctl->zc[0] + FSEA_LIT(0.002399252437457893, 2.3992525e-03) * ctl->zc[1] + FSEA_LIT(0.10314852423248065, 1.0314853e-01) * ctl->zc[2] - FSEA_LIT(0.14101114820671973, 1.4101115e-01) * ctl->zc[3] - FSEA_LIT(0.002399252437457893, 2.3992525e-03) * ctl->zc[4] + FSEA_LIT(0.7171532586316551, 7.1715325e-01) * ctl->zc[6] - FSEA_LIT(7.634742499433346e-05, 7.634742e-05) * F_r_ - FSEA_LIT(1.0441538437834309e-15, 1.0441538e-15) * theta_m + FSEA_LIT(10.791708522949037, 1.0791709e+01) * x_s;
        /* one test: the sum is finite only if every term is (an overflow fails too) */
        const fsea_real all_ = tau_ + i0_ + i1_ + c0_ + c1_ + c2_ + c3_ + c4_ + c5_ + c6_;
        if (!FSEA_FINITE(all_)) {
            ctl->status |= FSEA_CTL_STATUS_STATE;
            fsea_ctl_rest_from(ctl, theta_m, x_s);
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

#endif /* FSEA_CONTROL_H */
