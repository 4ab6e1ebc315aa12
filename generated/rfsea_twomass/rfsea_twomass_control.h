/* rfsea_twomass_control.h: generated from templates/control.h.j2 by rfsea-gen 0.1.0.
 * Do not edit: change the topology file and run `rfsea-gen generate rfsea_twomass.toml`.
 *
 * Reaction-force-sensing SEA, two-mass model: massless housing on the spring
 * Topology file rfsea_twomass.toml, sha256 7e38efeab32c9c9051675510fea6a438d3b98d4aa3a7fb6654d65641eb589591
 * Sample time 0.001 s (1000.0 Hz).
 *
 * Force and impedance control (Park, Paine & Oh 2017, Section IV, Fig. 12):
 *   F_s   = 141350.0*x_s   controlled (static spring) force [N]
 *   x_l = 0.00012732365673542143*theta_m + 1.0*x_s   load coordinate [m]
 *   outer loop, impedance (38): F_s^r = ref + M_g x_l'' + B_g x_l' + K_g x_l,
 *     derivatives from the filtered differentiator w_d^2/(s + w_d)^2, w_d = 10.694612042341697 Hz;
 *   inner loop: tau = C_ff F_s^r + C_fb (F_s^r - F_s) - d_hat, with the nominal model
 *     P_n(s) = K_n w_n^2/(s^2 + 2 zeta_n w_n s + w_n^2), K_n = -678.5532656839137 N/(N m),
 *     w_n = 10.694612042341697 Hz, zeta_n = 0.0760541799091267;
 *     C_ff = P_n^-1 w_f^2/(s + w_f)^2; C_fb = (k_p + k_d s/(tau_d s + 1))/K_n with
 *     k_p = 3.0, k_d = 0.03940536053464506 s, tau_d = 0.0007440893716470275 s;
 *     disturbance observer d_hat = Q (P_n^-1 F_s - tau), Q = w_q^2/(s + w_q)^2,
 *     w_f = w_q = 21.389224084683395 Hz; discretised by Tustin.
 *
 * Modes (RFSEA_TWOMASS_CTL_*):
 *   OPEN        the command is ref itself (a torque, N m);
 *   ZERO_FORCE  F_s^r = ref (normally 0, N): the actuator follows the load;
 *   IMPEDANCE   F_s^r = ref + M_g x_l'' + B_g x_l' + K_g x_l with the gains of init.
 * The paper's impedances (M_g kg, B_g N s/m, K_g N/m):
 *   low: 100.0, 700.0, 2000.0   (RFSEA_TWOMASS_CTL_LOW_M_G, _B_G, _K_G)
 *   middle: 100.0, 1000.0, 8000.0   (RFSEA_TWOMASS_CTL_MIDDLE_M_G, _B_G, _K_G)
 *   high: 100.0, 3000.0, 100000.0   (RFSEA_TWOMASS_CTL_HIGH_M_G, _B_G, _K_G)
 * An impedance must be checked for closed-loop stability before use
 * (rfsea-gen simulate --impedance does; the paper's three are stable).
 *
 * Use:
 *   #define RFSEA_TWOMASS_REAL float      (optional, before the first include; float or double)
 *   #include "rfsea_twomass_observer.h"   (optional; include it first when using both)
 *   #include "rfsea_twomass_control.h"
 *   rfsea_twomass_ctl_t ctl;
 *   rfsea_twomass_ctl_init(&ctl, RFSEA_TWOMASS_CTL_IMPEDANCE, RFSEA_TWOMASS_CTL_LOW_M_G, RFSEA_TWOMASS_CTL_LOW_B_G, RFSEA_TWOMASS_CTL_LOW_K_G);
 *   every 0.001 s, with the samples of this period:
 *     tau_m = rfsea_twomass_ctl_step(&ctl, ref, theta_m, x_s);   (hold it over the period)
 *
 *   rfsea_twomass_ctl_rest_from(&ctl, theta_m, x_s);   (optional, after init: start at rest at the samples)
 *
 * Faults (status flags, they stay set until the next init):
 *   RFSEA_TWOMASS_CTL_STATUS_INVALID  a non-finite ref or sample;
 *   RFSEA_TWOMASS_CTL_STATUS_RANGE    a finite sample beyond its sensor's limit
 *                            (RFSEA_TWOMASS_LIMIT_THETA_M, RFSEA_TWOMASS_LIMIT_X_S),
 *                            or (but in OPEN mode) a ref beyond RFSEA_TWOMASS_CTL_REF_LIMIT,
 *                            the largest force the sensors can show;
 *     either way the state is kept and the last command is returned;
 *   RFSEA_TWOMASS_CTL_STATUS_STATE    the state or the command became non-finite (an
 *     absurd ref): the controller restarts at rest at the current samples
 *     (rfsea_twomass_ctl_rest_from) and returns the last command.
 * The command is finite whatever the arguments.
 *
 * Verified with cc -std=c99 -O2 -Wall -Wextra -Wpedantic -Werror -Wshadow
 * -Wconversion -Wdouble-promotion, as C and as C++, in double and float.
 *
 * Portability: C99 and C++ (RFSEA_TWOMASS_INLINE is static inline), and C90
 * compilers such as Keil ARMCC 5 (RFSEA_TWOMASS_INLINE falls back to static
 * __inline; define it before the first include to choose another). The status
 * word is uint_least8_t (<stdint.h>), the flags u-suffixed constants that fit it.
 *
 * MISRA C:2012 (cppcheck's misra addon, this header alone, float and double):
 * no mandatory and no required finding; advisory ones remain (12.1 operator
 * precedence, 15.5 several returns, 2.5 unused macros, 20.10 the ## of
 * RFSEA_TWOMASS_LIT).
 * MISRA C:2012 deviations:
 *   Rule 5.6 (required): the typedef rfsea_twomass_real is written in both
 *     rfsea_twomass_observer.h and rfsea_twomass_control.h under one guard, so that
 *     either header stands alone; a project that includes them in different
 *     translation units sees two identical definitions of one type.
 */
#ifndef RFSEA_TWOMASS_CONTROL_H
#define RFSEA_TWOMASS_CONTROL_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#ifndef RFSEA_TWOMASS_REAL_DEFINED
#define RFSEA_TWOMASS_REAL_DEFINED
/* The non-finite and range guards need IEEE arithmetic: -ffast-math (or
   -ffinite-math-only) lets the compiler assume every value is finite and
   remove them. */
#if defined(__FAST_MATH__) || (defined(__FINITE_MATH_ONLY__) && __FINITE_MATH_ONLY__)
#error "rfsea_twomass: do not build this header with -ffast-math or -ffinite-math-only: its fault guards need IEEE arithmetic"
#endif
#ifndef RFSEA_TWOMASS_REAL
#define RFSEA_TWOMASS_REAL double
#endif
/* The storage class of every function: define it before the include to
   override it. A C90 compiler (Keil ARMCC 5 and the like) has no inline, but
   __inline. */
#ifndef RFSEA_TWOMASS_INLINE
#if defined(__cplusplus) || (defined(__STDC_VERSION__) && __STDC_VERSION__ >= 199901L)
#define RFSEA_TWOMASS_INLINE static inline
#else
#define RFSEA_TWOMASS_INLINE static __inline
#endif
#endif
typedef RFSEA_TWOMASS_REAL rfsea_twomass_real;

/* Constants carry an f suffix in a float build, so nothing promotes to double. */
#define RFSEA_TWOMASS_CAT_(a, b) a##b
#define RFSEA_TWOMASS_CAT(a, b) RFSEA_TWOMASS_CAT_(a, b)
#define RFSEA_TWOMASS_KIND_float 1
#define RFSEA_TWOMASS_KIND_double 2
#if RFSEA_TWOMASS_CAT(RFSEA_TWOMASS_KIND_, RFSEA_TWOMASS_REAL) == 1
#define RFSEA_TWOMASS_LIT(d, s) RFSEA_TWOMASS_CAT(s, f)
#elif RFSEA_TWOMASS_CAT(RFSEA_TWOMASS_KIND_, RFSEA_TWOMASS_REAL) == 2
#define RFSEA_TWOMASS_LIT(d, s) d
#else
#error "RFSEA_TWOMASS_REAL must be float or double"
#endif
/* true for finite values, false for NaN and infinities (IEEE arithmetic) */
#define RFSEA_TWOMASS_FINITE(v) ((v) - (v) == (v) - (v))
/* the largest |value| each sensor reports; a sample beyond it is a measurement fault */
#define RFSEA_TWOMASS_LIMIT_THETA_M RFSEA_TWOMASS_LIT(674651.8852261009, 6.746519e+05)  /* theta_m [rad] */
#define RFSEA_TWOMASS_LIMIT_X_S RFSEA_TWOMASS_LIT(2621.44, 2.62144e+03)  /* x_s [m] */
#endif

#define RFSEA_TWOMASS_CTL_OPEN 0u
#define RFSEA_TWOMASS_CTL_ZERO_FORCE 1u
#define RFSEA_TWOMASS_CTL_IMPEDANCE 2u
#define RFSEA_TWOMASS_CTL_STATUS_INVALID 1u
#define RFSEA_TWOMASS_CTL_STATUS_MODE 2u
#define RFSEA_TWOMASS_CTL_STATUS_RANGE 4u
#define RFSEA_TWOMASS_CTL_STATUS_STATE 8u
#define RFSEA_TWOMASS_CTL_REF_LIMIT RFSEA_TWOMASS_LIT(370540544.0, 3.7054054e+08)  /* N: |141350.0*x_s| at the sensor limits */
#define RFSEA_TWOMASS_CTL_LOW_M_G RFSEA_TWOMASS_LIT(100.0, 100.0)
#define RFSEA_TWOMASS_CTL_LOW_B_G RFSEA_TWOMASS_LIT(700.0, 700.0)
#define RFSEA_TWOMASS_CTL_LOW_K_G RFSEA_TWOMASS_LIT(2000.0, 2000.0)
#define RFSEA_TWOMASS_CTL_MIDDLE_M_G RFSEA_TWOMASS_LIT(100.0, 100.0)
#define RFSEA_TWOMASS_CTL_MIDDLE_B_G RFSEA_TWOMASS_LIT(1000.0, 1000.0)
#define RFSEA_TWOMASS_CTL_MIDDLE_K_G RFSEA_TWOMASS_LIT(8000.0, 8000.0)
#define RFSEA_TWOMASS_CTL_HIGH_M_G RFSEA_TWOMASS_LIT(100.0, 100.0)
#define RFSEA_TWOMASS_CTL_HIGH_B_G RFSEA_TWOMASS_LIT(3000.0, 3000.0)
#define RFSEA_TWOMASS_CTL_HIGH_K_G RFSEA_TWOMASS_LIT(100000.0, 100000.0)

typedef struct {
    rfsea_twomass_real zi[2];   /* filtered differentiator */
    rfsea_twomass_real zc[7];   /* inner force loop (C_ff, C_fb, disturbance observer) */
    rfsea_twomass_real M_g;
    rfsea_twomass_real B_g;
    rfsea_twomass_real K_g;
    rfsea_twomass_real tau;     /* last command */
    unsigned int mode;
    uint_least8_t status;
} rfsea_twomass_ctl_t;

/* mode: RFSEA_TWOMASS_CTL_OPEN, _ZERO_FORCE or _IMPEDANCE; the gains are used in IMPEDANCE
 * mode only. An unknown mode falls back to OPEN and sets RFSEA_TWOMASS_CTL_STATUS_MODE. */
RFSEA_TWOMASS_INLINE void rfsea_twomass_ctl_init(rfsea_twomass_ctl_t *ctl, unsigned int mode, rfsea_twomass_real M_g,
                                 rfsea_twomass_real B_g, rfsea_twomass_real K_g)
{
    ctl->zi[0] = RFSEA_TWOMASS_LIT(0.0, 0.0);
    ctl->zi[1] = RFSEA_TWOMASS_LIT(0.0, 0.0);
    ctl->zc[0] = RFSEA_TWOMASS_LIT(0.0, 0.0);
    ctl->zc[1] = RFSEA_TWOMASS_LIT(0.0, 0.0);
    ctl->zc[2] = RFSEA_TWOMASS_LIT(0.0, 0.0);
    ctl->zc[3] = RFSEA_TWOMASS_LIT(0.0, 0.0);
    ctl->zc[4] = RFSEA_TWOMASS_LIT(0.0, 0.0);
    ctl->zc[5] = RFSEA_TWOMASS_LIT(0.0, 0.0);
    ctl->zc[6] = RFSEA_TWOMASS_LIT(0.0, 0.0);
    ctl->M_g = (mode == RFSEA_TWOMASS_CTL_IMPEDANCE) ? M_g : RFSEA_TWOMASS_LIT(0.0, 0.0);
    ctl->B_g = (mode == RFSEA_TWOMASS_CTL_IMPEDANCE) ? B_g : RFSEA_TWOMASS_LIT(0.0, 0.0);
    ctl->K_g = (mode == RFSEA_TWOMASS_CTL_IMPEDANCE) ? K_g : RFSEA_TWOMASS_LIT(0.0, 0.0);
    ctl->tau = RFSEA_TWOMASS_LIT(0.0, 0.0);
    ctl->status = 0u;
    ctl->mode = mode;
    if (mode > RFSEA_TWOMASS_CTL_IMPEDANCE) {
        ctl->mode = RFSEA_TWOMASS_CTL_OPEN;
        ctl->status = RFSEA_TWOMASS_CTL_STATUS_MODE;
    }
}

/* Put the filters at rest at the samples y (mode, gains, command and status
 * kept): the differentiator at the load position, the force loop at its rest
 * with the measured force as reference. Samples that are not finite or beyond
 * their limits change nothing but the status. */
RFSEA_TWOMASS_INLINE void rfsea_twomass_ctl_rest_from(rfsea_twomass_ctl_t *ctl, rfsea_twomass_real theta_m, rfsea_twomass_real x_s)
{
    if (!(theta_m <= RFSEA_TWOMASS_LIMIT_THETA_M && theta_m >= -RFSEA_TWOMASS_LIMIT_THETA_M && x_s <= RFSEA_TWOMASS_LIMIT_X_S && x_s >= -RFSEA_TWOMASS_LIMIT_X_S)) {
        ctl->status |= (RFSEA_TWOMASS_FINITE(theta_m) && RFSEA_TWOMASS_FINITE(x_s)) ? RFSEA_TWOMASS_CTL_STATUS_RANGE : RFSEA_TWOMASS_CTL_STATUS_INVALID;
        return;
    }
    {
        const rfsea_twomass_real x_l_ = RFSEA_TWOMASS_LIT(0.00012732365673542143, 1.2732366e-04) * theta_m + x_s;
        ctl->zi[0] = RFSEA_TWOMASS_LIT(1.000000000000005, 1.0) * x_l_;
        ctl->zi[1] = RFSEA_TWOMASS_LIT(0.0, 0.0);
        ctl->zc[0] = RFSEA_TWOMASS_LIT(7.8261112160275506, 7.8261113) * x_s;
        ctl->zc[1] = RFSEA_TWOMASS_LIT(0.0, 0.0);
        ctl->zc[2] = RFSEA_TWOMASS_LIT(0.0, 0.0);
        ctl->zc[3] = RFSEA_TWOMASS_LIT(7.826111216027701, 7.8261113) * x_s;
        ctl->zc[4] = RFSEA_TWOMASS_LIT(0.0, 0.0);
        ctl->zc[5] = RFSEA_TWOMASS_LIT(0.0, 0.0);
        ctl->zc[6] = RFSEA_TWOMASS_LIT(0.0, 0.0);
        (void)x_l_;
    }
}

/* One sample: ref (torque in OPEN mode, spring-force reference offset otherwise)
 * and the samples y[k]; returns the command tau_m[k] [N*m]. */
RFSEA_TWOMASS_INLINE rfsea_twomass_real rfsea_twomass_ctl_step(rfsea_twomass_ctl_t *ctl, rfsea_twomass_real ref, rfsea_twomass_real theta_m, rfsea_twomass_real x_s)
{
    if (!(RFSEA_TWOMASS_FINITE(ref) && theta_m <= RFSEA_TWOMASS_LIMIT_THETA_M && theta_m >= -RFSEA_TWOMASS_LIMIT_THETA_M && x_s <= RFSEA_TWOMASS_LIMIT_X_S && x_s >= -RFSEA_TWOMASS_LIMIT_X_S)) {
        ctl->status |= (RFSEA_TWOMASS_FINITE(ref) && RFSEA_TWOMASS_FINITE(theta_m) && RFSEA_TWOMASS_FINITE(x_s)) ? RFSEA_TWOMASS_CTL_STATUS_RANGE : RFSEA_TWOMASS_CTL_STATUS_INVALID;
        return ctl->tau;
    }
    if (ctl->mode == RFSEA_TWOMASS_CTL_OPEN) {
        ctl->tau = ref;
        return ref;
    }
    if (!(ref <= RFSEA_TWOMASS_CTL_REF_LIMIT && ref >= -RFSEA_TWOMASS_CTL_REF_LIMIT)) {
        ctl->status |= RFSEA_TWOMASS_CTL_STATUS_RANGE;
        return ctl->tau;
    }
    {
        const rfsea_twomass_real x_l_ = RFSEA_TWOMASS_LIT(0.00012732365673542143, 1.2732366e-04) * theta_m + x_s;
        const rfsea_twomass_real d0_ = x_l_;
        const rfsea_twomass_real d1_ = -RFSEA_TWOMASS_LIT(2.113276840416687, 2.113277) * ctl->zi[0] + RFSEA_TWOMASS_LIT(0.936044688127717, 9.360447e-01) * ctl->zi[1] + RFSEA_TWOMASS_LIT(2.113276840416687, 2.113277) * x_l_;
        const rfsea_twomass_real d2_ = -RFSEA_TWOMASS_LIT(4226.553680833373, 4.2265537e+03) * ctl->zi[0] - RFSEA_TWOMASS_LIT(127.91062374456615, 1.2791062e+02) * ctl->zi[1] + RFSEA_TWOMASS_LIT(4226.553680833373, 4.2265537e+03) * x_l_;
        const rfsea_twomass_real F_r_ = ref + ctl->K_g * d0_ + ctl->B_g * d1_ + ctl->M_g * d2_;
        const rfsea_twomass_real tau_ = RFSEA_TWOMASS_LIT(67.71834510580435, 6.7718346e+01) * ctl->zc[0] + RFSEA_TWOMASS_LIT(1.3788283902706135, 1.3788284) * ctl->zc[1] + RFSEA_TWOMASS_LIT(62.98250253012392, 6.2982502e+01) * ctl->zc[2] - RFSEA_TWOMASS_LIT(67.71834510580435, 6.7718346e+01) * ctl->zc[3] - RFSEA_TWOMASS_LIT(1.3788283902706133, 1.3788284) * ctl->zc[4] + RFSEA_TWOMASS_LIT(18061.332901903883, 1.8061332e+04) * ctl->zc[5] + RFSEA_TWOMASS_LIT(7.960795563544501, 7.9607954) * ctl->zc[6] - RFSEA_TWOMASS_LIT(0.05653232417909711, 5.6532323e-02) * F_r_ + RFSEA_TWOMASS_LIT(7990.844022715377, 7.990844e+03) * x_s;
        const rfsea_twomass_real i0_ = RFSEA_TWOMASS_LIT(0.9978867231595835, 9.978867e-01) * ctl->zi[0] + RFSEA_TWOMASS_LIT(0.000936044688127677, 9.360447e-04) * ctl->zi[1] + RFSEA_TWOMASS_LIT(0.002113276840416678, 2.1132769e-03) * x_l_;
        const rfsea_twomass_real i1_ = -RFSEA_TWOMASS_LIT(4.226553680833374, 4.226554) * ctl->zi[0] + RFSEA_TWOMASS_LIT(0.872089376255434, 8.720894e-01) * ctl->zi[1] + RFSEA_TWOMASS_LIT(4.226553680833374, 4.226554) * x_l_;
        const rfsea_twomass_real c0_ = RFSEA_TWOMASS_LIT(0.9920707659421107, 9.920708e-01) * ctl->zc[0] + RFSEA_TWOMASS_LIT(0.000878034207215521, 8.780342e-04) * ctl->zc[1] + RFSEA_TWOMASS_LIT(4.390171036077605e-07, 4.390171e-07) * F_r_;
        const rfsea_twomass_real c1_ = -RFSEA_TWOMASS_LIT(15.85846811577865, 1.5858468e+01) * ctl->zc[0] + RFSEA_TWOMASS_LIT(0.7560684144310275, 7.560684e-01) * ctl->zc[1] + RFSEA_TWOMASS_LIT(0.0008780342072155137, 8.780342e-04) * F_r_;
        const rfsea_twomass_real c2_ = RFSEA_TWOMASS_LIT(0.1961992258834926, 1.9619922e-01) * ctl->zc[2] + RFSEA_TWOMASS_LIT(0.0005980996129417463, 5.980996e-04) * F_r_ - RFSEA_TWOMASS_LIT(84.54138028931584, 8.454138e+01) * x_s;
        const rfsea_twomass_real c3_ = RFSEA_TWOMASS_LIT(0.9920707659421107, 9.920708e-01) * ctl->zc[3] + RFSEA_TWOMASS_LIT(0.0008780342072155184, 8.780342e-04) * ctl->zc[4] + RFSEA_TWOMASS_LIT(0.06205506759495625, 6.2055066e-02) * x_s;
        const rfsea_twomass_real c4_ = -RFSEA_TWOMASS_LIT(15.85846811577865, 1.5858468e+01) * ctl->zc[3] + RFSEA_TWOMASS_LIT(0.7560684144310275, 7.560684e-01) * ctl->zc[4] + RFSEA_TWOMASS_LIT(124.11013518991287, 1.2411014e+02) * x_s;
        const rfsea_twomass_real c5_ = RFSEA_TWOMASS_LIT(2.9729511729460746e-05, 2.9729512e-05) * ctl->zc[0] + RFSEA_TWOMASS_LIT(6.053292462687505e-07, 6.0532926e-07) * ctl->zc[1] + RFSEA_TWOMASS_LIT(2.7650395838743227e-05, 2.7650396e-05) * ctl->zc[2] - RFSEA_TWOMASS_LIT(2.9729511729460746e-05, 2.9729512e-05) * ctl->zc[3] - RFSEA_TWOMASS_LIT(6.053292462687505e-07, 6.0532926e-07) * ctl->zc[4] + ctl->zc[5] + RFSEA_TWOMASS_LIT(0.0008815291326262346, 8.815291e-04) * ctl->zc[6] - RFSEA_TWOMASS_LIT(2.481865722132198e-08, 2.4818657e-08) * F_r_ + RFSEA_TWOMASS_LIT(0.003508117198233861, 3.5081173e-03) * x_s;
        const rfsea_twomass_real c6_ = RFSEA_TWOMASS_LIT(0.05945902345892149, 5.9459023e-02) * ctl->zc[0] + RFSEA_TWOMASS_LIT(0.001210658492537501, 1.2106585e-03) * ctl->zc[1] + RFSEA_TWOMASS_LIT(0.05530079167748645, 5.530079e-02) * ctl->zc[2] - RFSEA_TWOMASS_LIT(0.05945902345892149, 5.9459023e-02) * ctl->zc[3] - RFSEA_TWOMASS_LIT(0.001210658492537501, 1.2106585e-03) * ctl->zc[4] + RFSEA_TWOMASS_LIT(0.7630582652524691, 7.6305825e-01) * ctl->zc[6] - RFSEA_TWOMASS_LIT(4.963731444264395e-05, 4.9637314e-05) * F_r_ + RFSEA_TWOMASS_LIT(7.016234396467722, 7.0162344) * x_s;
        /* one test: the sum is finite only if every term is (an overflow fails too) */
        const rfsea_twomass_real all_ = tau_ + i0_ + i1_ + c0_ + c1_ + c2_ + c3_ + c4_ + c5_ + c6_;
        if (!RFSEA_TWOMASS_FINITE(all_)) {
            ctl->status |= RFSEA_TWOMASS_CTL_STATUS_STATE;
            rfsea_twomass_ctl_rest_from(ctl, theta_m, x_s);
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

#endif /* RFSEA_TWOMASS_CONTROL_H */
