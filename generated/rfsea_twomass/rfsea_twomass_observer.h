/* rfsea_twomass_observer.h: generated from templates/observer.h.j2 by rfsea-gen 0.1.0.
 * Do not edit: change the topology file and run `rfsea-gen generate rfsea_twomass.toml`.
 *
 * Reaction-force-sensing SEA, two-mass model: massless housing on the spring
 * Topology file rfsea_twomass.toml, sha256 7e38efeab32c9c9051675510fea6a438d3b98d4aa3a7fb6654d65641eb589591
 * Model: linear, exact; sample time 0.001 s (1000.0 Hz).
 *
 * Observers of the external force:
 *   - a steady-state Kalman filter in filtered (current-estimate) form, on the
 *     augmented model discretised with a zero-order hold on the inputs
 *     (spectral radius of the error dynamics 0.8050039092336341);
 *   - a model-inverse external force observer (EFO) with a critically damped
 *     Q filter of order 2 at 25.0 Hz, discretised by Tustin.
 *
 * State x (SI units):
 *   x[0] theta_m [rad]
 *   x[1] x_s [m]
 *   x[2] theta_m_dot [rad/s]
 *   x[3] x_s_dot [m/s]
 *   x[4] F_ext [N]
 * Inputs: tau_m [N*m]
 * Measured: theta_m [rad], x_s [m]
 * Estimated: F_ext [N]
 *
 * Use:
 *   #define RFSEA_TWOMASS_REAL float      (optional, before the include: float or double, default double)
 *   #include "rfsea_twomass_observer.h"
 *   rfsea_twomass_kf_t kf;   rfsea_twomass_kf_init_from(&kf, theta_m, x_s);   (or rfsea_twomass_kf_init(&kf): from zero)
 *   rfsea_twomass_efo_t efo; rfsea_twomass_efo_init_from(&efo, theta_m, x_s);   (or rfsea_twomass_efo_init(&efo))
 *   every 0.001 s, with the samples of this period and the input held over it:
 *     F_kf  = rfsea_twomass_kf_step(&kf, tau_m, theta_m, x_s);
 *     F_efo = rfsea_twomass_efo_step(&efo, theta_m, x_s);
 *   (rfsea_twomass_kf_update then rfsea_twomass_kf_predict is the same filter in two calls.)
 *
 * init_from starts at rest at the first samples (the filters' fixed point for
 * constant samples and zero input), so a boot at any position gives no
 * spurious force; init starts from zero.
 *
 * Faults (status flags, they stay set until the next init or init_from):
 *   RFSEA_TWOMASS_STATUS_MEASUREMENT  a NaN or infinite sample;
 *   RFSEA_TWOMASS_STATUS_RANGE        a finite sample beyond its sensor's limit
 *                            (RFSEA_TWOMASS_LIMIT_THETA_M, RFSEA_TWOMASS_LIMIT_X_S);
 *     either way the correction is skipped: the KF estimate is the prediction,
 *     the EFO holds its last estimate;
 *   RFSEA_TWOMASS_STATUS_INPUT        a non-finite input: replaced by 0;
 *   RFSEA_TWOMASS_STATUS_STATE        the state left its bounds or became non-finite:
 *     the KF restarts at rest at its filtered samples C x[k|k] (in predict),
 *     the EFO at the current samples (returning the estimate there). The
 *     bounds are 8 times the largest
 *     state that samples within their limits can reach, so only a fault
 *     (an absurd input, a corrupted state) trips them.
 * The outputs are finite whatever the arguments.
 *
 * Verified with cc -std=c99 -O2 -Wall -Wextra -Wpedantic -Werror -Wshadow
 * -Wconversion -Wdouble-promotion, as C and as C++ (with ASan and UBSan too),
 * and for Cortex-M4F with arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb
 * -mfpu=fpv4-sp-d16 -mfloat-abi=hard -Os (float: no double-precision or libm
 * calls).
 * Never build it with -ffast-math: the non-finite test relies on IEEE
 * arithmetic.
 *
 * Portability: C99 and C++ (RFSEA_TWOMASS_INLINE is static inline), and C90
 * compilers such as Keil ARMCC 5 (RFSEA_TWOMASS_INLINE falls back to static
 * __inline; define it before the include to choose another). Status words
 * are uint_least8_t (<stdint.h>), the flags u-suffixed constants that fit it.
 *
 * MISRA C:2012 (cppcheck's misra addon, this header alone, float and double):
 * no mandatory and no required finding; advisory ones remain, among them
 * 12.1 operator precedence, 15.5 several returns, 2.5 unused macros, 17.8 a
 * non-finite input replaced in its parameter, 20.10 the ## of RFSEA_TWOMASS_LIT.
 * MISRA C:2012 deviations:
 *   Rule 5.6 (required): the typedef rfsea_twomass_real is written in both
 *     rfsea_twomass_observer.h and rfsea_twomass_control.h under one guard, so that
 *     either header stands alone; a project that includes them in different
 *     translation units sees two identical definitions of one type.
 */
#ifndef RFSEA_TWOMASS_OBSERVER_H
#define RFSEA_TWOMASS_OBSERVER_H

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

#define RFSEA_TWOMASS_TS 0.001  /* sample time, s */
#define RFSEA_TWOMASS_N_STATES 5
#define RFSEA_TWOMASS_X_THETA_M 0
#define RFSEA_TWOMASS_X_X_S 1
#define RFSEA_TWOMASS_X_THETA_M_DOT 2
#define RFSEA_TWOMASS_X_X_S_DOT 3
#define RFSEA_TWOMASS_X_F_EXT 4
#define RFSEA_TWOMASS_STATUS_MEASUREMENT 1u
#define RFSEA_TWOMASS_STATUS_INPUT 2u
#define RFSEA_TWOMASS_STATUS_RANGE 4u
#define RFSEA_TWOMASS_STATUS_STATE 8u

/* Kalman filter. Between calls x holds x[k|k-1]; after update, x[k|k]. */
typedef struct {
    rfsea_twomass_real x[5];
    uint_least8_t status;
} rfsea_twomass_kf_t;

RFSEA_TWOMASS_INLINE void rfsea_twomass_kf_init(rfsea_twomass_kf_t *kf)
{
    kf->x[0] = RFSEA_TWOMASS_LIT(0.0, 0.0);
    kf->x[1] = RFSEA_TWOMASS_LIT(0.0, 0.0);
    kf->x[2] = RFSEA_TWOMASS_LIT(0.0, 0.0);
    kf->x[3] = RFSEA_TWOMASS_LIT(0.0, 0.0);
    kf->x[4] = RFSEA_TWOMASS_LIT(0.0, 0.0);
    kf->status = 0u;
}

/* Start at rest at the samples y: x[k|k-1] is the filter's fixed point for
 * constant y and zero input, so the next steps see no transient. Samples that
 * are not finite or beyond their limits start from zero, with the flag set. */
RFSEA_TWOMASS_INLINE void rfsea_twomass_kf_init_from(rfsea_twomass_kf_t *kf, rfsea_twomass_real theta_m, rfsea_twomass_real x_s)
{
    rfsea_twomass_kf_init(kf);
    if (!(theta_m <= RFSEA_TWOMASS_LIMIT_THETA_M && theta_m >= -RFSEA_TWOMASS_LIMIT_THETA_M && x_s <= RFSEA_TWOMASS_LIMIT_X_S && x_s >= -RFSEA_TWOMASS_LIMIT_X_S)) {
        kf->status |= (RFSEA_TWOMASS_FINITE(theta_m) && RFSEA_TWOMASS_FINITE(x_s)) ? RFSEA_TWOMASS_STATUS_RANGE : RFSEA_TWOMASS_STATUS_MEASUREMENT;  /* init cleared it */
        return;
    }
    kf->x[0] = theta_m + RFSEA_TWOMASS_LIT(2.6048036749147516, 2.6048036) * x_s;
    kf->x[1] = RFSEA_TWOMASS_LIT(0.9996725114538053, 9.9967253e-01) * x_s;
    kf->x[2] = RFSEA_TWOMASS_LIT(3894.484987744796, 3.894485e+03) * x_s;
    kf->x[3] = -RFSEA_TWOMASS_LIT(0.4917361899510808, 4.917362e-01) * x_s;
    kf->x[4] = RFSEA_TWOMASS_LIT(141376.1752780751, 1.4137617e+05) * x_s;
}

/* Correct with the samples y[k]; returns the estimate of F_ext at k. */
RFSEA_TWOMASS_INLINE rfsea_twomass_real rfsea_twomass_kf_update(rfsea_twomass_kf_t *kf, rfsea_twomass_real theta_m, rfsea_twomass_real x_s)
{
    if (!(theta_m <= RFSEA_TWOMASS_LIMIT_THETA_M && theta_m >= -RFSEA_TWOMASS_LIMIT_THETA_M && x_s <= RFSEA_TWOMASS_LIMIT_X_S && x_s >= -RFSEA_TWOMASS_LIMIT_X_S)) {
        kf->status |= (RFSEA_TWOMASS_FINITE(theta_m) && RFSEA_TWOMASS_FINITE(x_s)) ? RFSEA_TWOMASS_STATUS_RANGE : RFSEA_TWOMASS_STATUS_MEASUREMENT;
        return kf->x[4];
    }
    {
        const rfsea_twomass_real e0_ = theta_m - (kf->x[0]);
        const rfsea_twomass_real e1_ = x_s - (kf->x[1]);
        kf->x[0] += RFSEA_TWOMASS_LIT(0.9603718453341855, 9.6037185e-01) * e0_ - RFSEA_TWOMASS_LIT(3.219571080084471, 3.219571) * e1_;
        kf->x[1] += -RFSEA_TWOMASS_LIT(4.860919008475525e-05, 4.860919e-05) * e0_ + RFSEA_TWOMASS_LIT(0.5761144406181402, 5.761144e-01) * e1_;
        kf->x[2] += RFSEA_TWOMASS_LIT(1069.5849282105542, 1.069585e+03) * e0_ - RFSEA_TWOMASS_LIT(6554.886259226832, 6.554886e+03) * e1_;
        kf->x[3] += -RFSEA_TWOMASS_LIT(0.1051348757305124, 1.05134875e-01) * e0_ + RFSEA_TWOMASS_LIT(243.76402031600938, 2.4376402e+02) * e1_;
        kf->x[4] += RFSEA_TWOMASS_LIT(232.2774436749353, 2.3227745e+02) * e0_ + RFSEA_TWOMASS_LIT(1847506.2591184315, 1.8475062e+06) * e1_;
    }
    return kf->x[4];
}

/* Propagate to k+1 with the input held over the sample. */
RFSEA_TWOMASS_INLINE void rfsea_twomass_kf_predict(rfsea_twomass_kf_t *kf, rfsea_twomass_real tau_m)
{
    if (!RFSEA_TWOMASS_FINITE(tau_m)) {
        kf->status |= RFSEA_TWOMASS_STATUS_INPUT;
        tau_m = RFSEA_TWOMASS_LIT(0.0, 0.0);
    }
    {
        const rfsea_twomass_real x0_ = (RFSEA_TWOMASS_LIT(0.0004662739515238426, 4.6627395e-04) * kf->x[3] + RFSEA_TWOMASS_LIT(3.4321150968699502e-09, 3.432115e-09) * kf->x[4]) + ((RFSEA_TWOMASS_LIT(0.07787910857557775, 7.787911e-02) * tau_m + kf->x[0]) + (RFSEA_TWOMASS_LIT(1.4011206761279398, 1.4011207) * kf->x[1] + RFSEA_TWOMASS_LIT(0.0009953271005391597, 9.953271e-04) * kf->x[2]));
        const rfsea_twomass_real x1_ = (-RFSEA_TWOMASS_LIT(5.810860805323409e-11, 5.8108608e-11) * kf->x[2] + RFSEA_TWOMASS_LIT(0.0009941220084170284, 9.94122e-04) * kf->x[3]) + (RFSEA_TWOMASS_LIT(1.4650040492190055e-08, 1.465004e-08) * kf->x[4] + (-RFSEA_TWOMASS_LIT(9.912420772040609e-06, 9.912421e-06) * tau_m + RFSEA_TWOMASS_LIT(0.9977508209684167, 9.977508e-01) * kf->x[1]));
        const rfsea_twomass_real x2_ = (RFSEA_TWOMASS_LIT(0.9906687538665404, 9.906688e-01) * kf->x[2] + RFSEA_TWOMASS_LIT(1.3963207972151945, 1.3963208) * kf->x[3]) + (RFSEA_TWOMASS_LIT(1.3713939750701257e-05, 1.371394e-05) * kf->x[4] + (RFSEA_TWOMASS_LIT(155.510583255408, 1.5551059e+02) * tau_m + RFSEA_TWOMASS_LIT(2796.8164293389173, 2.7968164e+03) * kf->x[1]));
        const rfsea_twomass_real x3_ = (-RFSEA_TWOMASS_LIT(1.1579277716054575e-07, 1.1579278e-07) * kf->x[2] + RFSEA_TWOMASS_LIT(0.9875172120582414, 9.8751724e-01) * kf->x[3]) + (RFSEA_TWOMASS_LIT(2.9238882600500836e-05, 2.9238883e-05) * kf->x[4] + (-RFSEA_TWOMASS_LIT(0.019786462181386046, 1.9786462e-02) * tau_m - RFSEA_TWOMASS_LIT(4.489016950581928, 4.489017) * kf->x[1]));
        const rfsea_twomass_real x4_ = kf->x[4];
        if (!(x0_ * x0_ <= RFSEA_TWOMASS_LIT(308861757621590.2, 3.0886177e+14) && x1_ * x1_ <= RFSEA_TWOMASS_LIT(2497340373.6720867, 2.4973404e+09) && x2_ * x2_ <= RFSEA_TWOMASS_LIT(1.5302311828252593e+20, 1.5302311e+20) && x3_ * x3_ <= RFSEA_TWOMASS_LIT(553777129610514.4, 5.5377714e+14) && x4_ * x4_ <= RFSEA_TWOMASS_LIT(2.334163307816828e+22, 2.3341632e+22))) {
            /* restart at rest at the filtered samples C x[k|k] (the call reads them first) */
            const uint_least8_t status_ = kf->status | RFSEA_TWOMASS_STATUS_STATE;
            rfsea_twomass_kf_init_from(kf, kf->x[0], kf->x[1]);
            kf->status = status_;
            return;
        }
        kf->x[0] = x0_;
        kf->x[1] = x1_;
        kf->x[2] = x2_;
        kf->x[3] = x3_;
        kf->x[4] = x4_;
    }
}

/* The storage class of the steps' slow paths: with GCC and Clang they are
 * cold and kept out of line (not inline: noinline contradicts it), so the
 * fast path needs no registers saved for them and its test is one branch to
 * a tail call; elsewhere, as every other function. */
#if defined(__GNUC__)
#define RFSEA_TWOMASS_COLD_ static __attribute__((__noinline__, __cold__, __unused__))
#else
#define RFSEA_TWOMASS_COLD_ RFSEA_TWOMASS_INLINE
#endif

/* The fused step's slow path, when its one test fails: rejected samples, or
 * the same filter in two calls, which replace a non-finite input by 0 and
 * restart a state out of its bounds (a false alarm costs only time). */
RFSEA_TWOMASS_COLD_ rfsea_twomass_real rfsea_twomass_kf_step_fault_(rfsea_twomass_kf_t *kf, rfsea_twomass_real tau_m, rfsea_twomass_real theta_m, rfsea_twomass_real x_s)
{
    rfsea_twomass_real estimate_;
    if (!(theta_m <= RFSEA_TWOMASS_LIMIT_THETA_M && theta_m >= -RFSEA_TWOMASS_LIMIT_THETA_M && x_s <= RFSEA_TWOMASS_LIMIT_X_S && x_s >= -RFSEA_TWOMASS_LIMIT_X_S)) {
        kf->status |= (RFSEA_TWOMASS_FINITE(theta_m) && RFSEA_TWOMASS_FINITE(x_s)) ? RFSEA_TWOMASS_STATUS_RANGE : RFSEA_TWOMASS_STATUS_MEASUREMENT;
        estimate_ = kf->x[4];
        rfsea_twomass_kf_predict(kf, tau_m);
        return estimate_;
    }
    estimate_ = rfsea_twomass_kf_update(kf, theta_m, x_s);
    rfsea_twomass_kf_predict(kf, tau_m);
    /* only a corrupted state gives an estimate out of its bound: the one at rest instead */
    if (!(estimate_ * estimate_ <= RFSEA_TWOMASS_LIT(2.334163307816828e+22, 2.3341632e+22))) {
        return kf->x[4];
    }
    return estimate_;
}

/* Update with y[k], then predict with u[k]; returns the estimate at k.
 * Fused: x[k+1|k] = Ad x + (Ad M) e + Bd u with e = y - C x. */
RFSEA_TWOMASS_INLINE rfsea_twomass_real rfsea_twomass_kf_step(rfsea_twomass_kf_t *kf, rfsea_twomass_real tau_m, rfsea_twomass_real theta_m, rfsea_twomass_real x_s)
{
    rfsea_twomass_real estimate_;
    {
        const rfsea_twomass_real e0_ = theta_m - (kf->x[0]);
        const rfsea_twomass_real e1_ = x_s - (kf->x[1]);
        const rfsea_twomass_real x0_ = (-RFSEA_TWOMASS_LIT(8.816619493163168, 8.81662) * e1_ + (RFSEA_TWOMASS_LIT(1.4011206761279398, 1.4011207) * kf->x[1] + RFSEA_TWOMASS_LIT(0.0009953271005391597, 9.953271e-04) * kf->x[2])) + ((RFSEA_TWOMASS_LIT(0.0004662739515238426, 4.6627395e-04) * kf->x[3] + RFSEA_TWOMASS_LIT(3.4321150968699502e-09, 3.432115e-09) * kf->x[4]) + ((RFSEA_TWOMASS_LIT(0.07787910857557775, 7.787911e-02) * tau_m + kf->x[0]) + RFSEA_TWOMASS_LIT(2.024842378918075, 2.0248423) * e0_));
        const rfsea_twomass_real x1_ = (RFSEA_TWOMASS_LIT(0.8442162559558463, 8.442162e-01) * e1_ + (-RFSEA_TWOMASS_LIT(9.912420772040609e-06, 9.912421e-06) * tau_m + RFSEA_TWOMASS_LIT(0.9977508209684167, 9.977508e-01) * kf->x[1])) + ((-RFSEA_TWOMASS_LIT(5.810860805323409e-11, 5.8108608e-11) * kf->x[2] + RFSEA_TWOMASS_LIT(0.0009941220084170284, 9.94122e-04) * kf->x[3]) + (RFSEA_TWOMASS_LIT(1.4650040492190055e-08, 1.465004e-08) * kf->x[4] - RFSEA_TWOMASS_LIT(0.0001496760312656789, 1.4967604e-04) * e0_));
        const rfsea_twomass_real x2_ = (-RFSEA_TWOMASS_LIT(4516.725308758316, 4.516725e+03) * e1_ + (RFSEA_TWOMASS_LIT(155.510583255408, 1.5551059e+02) * tau_m + RFSEA_TWOMASS_LIT(2796.8164293389173, 2.7968164e+03) * kf->x[1])) + ((RFSEA_TWOMASS_LIT(0.9906687538665404, 9.906688e-01) * kf->x[2] + RFSEA_TWOMASS_LIT(1.3963207972151945, 1.3963208) * kf->x[3]) + (RFSEA_TWOMASS_LIT(1.3713939750701257e-05, 1.371394e-05) * kf->x[4] + RFSEA_TWOMASS_LIT(1059.3248004287098, 1.0593248e+03) * e0_));
        const rfsea_twomass_real x3_ = (RFSEA_TWOMASS_LIT(292.15475587570245, 2.9215475e+02) * e1_ + (-RFSEA_TWOMASS_LIT(0.019786462181386046, 1.9786462e-02) * tau_m - RFSEA_TWOMASS_LIT(4.489016950581928, 4.489017) * kf->x[1])) + ((-RFSEA_TWOMASS_LIT(1.1579277716054575e-07, 1.1579278e-07) * kf->x[2] + RFSEA_TWOMASS_LIT(0.9875172120582414, 9.8751724e-01) * kf->x[3]) + (RFSEA_TWOMASS_LIT(2.9238882600500836e-05, 2.9238883e-05) * kf->x[4] - RFSEA_TWOMASS_LIT(0.09693660919613142, 9.6936606e-02) * e0_));
        const rfsea_twomass_real x4_ = RFSEA_TWOMASS_LIT(1847506.2591184315, 1.8475062e+06) * e1_ + (kf->x[4] + RFSEA_TWOMASS_LIT(232.2774436749353, 2.3227745e+02) * e0_);
        /* one test on the fast path, after the step: every sample within its limit
         * and every new state within its bound (a non-finite input leaves NaN
         * in the new state); the slow path tests each on its own */
        const rfsea_twomass_real test_ = theta_m * RFSEA_TWOMASS_LIT(2.6646233031126e+302, 5.043821e+32) + x_s * RFSEA_TWOMASS_LIT(6.85765508599211e+304, 1.2980741e+35) + x0_ * RFSEA_TWOMASS_LIT(1.0229007349588091e+301, 1.9362318e+31) + x1_ * RFSEA_TWOMASS_LIT(3.5973002738171913e+303, 6.80927e+33) + x2_ * RFSEA_TWOMASS_LIT(1.4532389723168977e+298, 2.750812e+28) + x3_ * RFSEA_TWOMASS_LIT(7.639203019090516e+300, 1.446012e+31) + x4_ * RFSEA_TWOMASS_LIT(1.1766571577039473e+297, 2.2272748e+27);
        estimate_ = x4_;  /* a random walk predicts itself: x[k+1|k] = x[k|k] */
        if (!(RFSEA_TWOMASS_FINITE(test_))) {
            return rfsea_twomass_kf_step_fault_(kf, tau_m, theta_m, x_s);
        }
        kf->x[0] = x0_;
        kf->x[1] = x1_;
        kf->x[2] = x2_;
        kf->x[3] = x3_;
        kf->x[4] = x4_;
    }
    return estimate_;
}

/* Kalman filter, runtime form: the same filter as rfsea_twomass_kf_step, with its
 * matrices read from a gains struct, so firmware can load gains designed for
 * other parameter values or another sample time without a rebuild
 * (`rfsea-gen gains TOPOLOGY --param NAME=VALUE --sample-time T` prints a
 * rfsea_twomass_kf_gains_t; rfsea_twomass_kf_default_gains is the design above). The
 * state is a rfsea_twomass_kf_t, with the same status flags:
 *   rfsea_twomass_kfg_init_from(&kf, &gains, theta_m, x_s);   (or rfsea_twomass_kfg_init(&kf))
 *   F_kf = rfsea_twomass_kfg_step(&kf, &gains, tau_m, theta_m, x_s);
 *   (rfsea_twomass_kfg_update then rfsea_twomass_kfg_predict is the same filter in two calls.)
 * The literal rfsea_twomass_kf_step is the faster: use it when the gains are fixed.
 * A struct from other parameter values is only as good as that design: the
 * same states, inputs and outputs, in the same order. */
typedef struct {
    rfsea_twomass_real Ad[5][5];  /* state transition (zero-order hold) */
    rfsea_twomass_real AM[5][2];  /* fused step's innovation gain, Ad M */
    rfsea_twomass_real Bd[5][1];  /* input matrix (zero-order hold) */
    rfsea_twomass_real C[2][5];  /* measurement matrix: the innovation e = y - C x */
    rfsea_twomass_real M[5][2];  /* update gain: x[k|k] = x[k|k-1] + M e */
    rfsea_twomass_real rest[5][2];  /* init_from: x[k|k-1] = rest y */
    rfsea_twomass_real limit[2];  /* sensor limits: a sample beyond is a fault */
    rfsea_twomass_real bound_square[5];  /* squared state bounds: a state beyond is a fault */
} rfsea_twomass_kf_gains_t;

/* The gains of rfsea_twomass_kf_step, the design of the topology file. */
static const rfsea_twomass_kf_gains_t rfsea_twomass_kf_default_gains = {
    {  /* Ad: state transition (zero-order hold) */
        {RFSEA_TWOMASS_LIT(1.0, 1.0), RFSEA_TWOMASS_LIT(1.4011206761279398, 1.4011207), RFSEA_TWOMASS_LIT(0.0009953271005391597, 9.953271e-04), RFSEA_TWOMASS_LIT(0.0004662739515238426, 4.6627395e-04), RFSEA_TWOMASS_LIT(3.4321150968699502e-09, 3.432115e-09)},
        {RFSEA_TWOMASS_LIT(0.0, 0.0), RFSEA_TWOMASS_LIT(0.9977508209684167, 9.977508e-01), RFSEA_TWOMASS_LIT(-5.810860805323409e-11, -5.8108608e-11), RFSEA_TWOMASS_LIT(0.0009941220084170284, 9.94122e-04), RFSEA_TWOMASS_LIT(1.4650040492190055e-08, 1.465004e-08)},
        {RFSEA_TWOMASS_LIT(0.0, 0.0), RFSEA_TWOMASS_LIT(2796.8164293389173, 2.7968164e+03), RFSEA_TWOMASS_LIT(0.9906687538665404, 9.906688e-01), RFSEA_TWOMASS_LIT(1.3963207972151945, 1.3963208), RFSEA_TWOMASS_LIT(1.3713939750701257e-05, 1.371394e-05)},
        {RFSEA_TWOMASS_LIT(0.0, 0.0), RFSEA_TWOMASS_LIT(-4.489016950581928, -4.489017), RFSEA_TWOMASS_LIT(-1.1579277716054575e-07, -1.1579278e-07), RFSEA_TWOMASS_LIT(0.9875172120582414, 9.8751724e-01), RFSEA_TWOMASS_LIT(2.9238882600500836e-05, 2.9238883e-05)},
        {RFSEA_TWOMASS_LIT(0.0, 0.0), RFSEA_TWOMASS_LIT(0.0, 0.0), RFSEA_TWOMASS_LIT(0.0, 0.0), RFSEA_TWOMASS_LIT(0.0, 0.0), RFSEA_TWOMASS_LIT(1.0, 1.0)}
    },
    {  /* AM: fused step's innovation gain, Ad M */
        {RFSEA_TWOMASS_LIT(2.024842378918075, 2.0248423), RFSEA_TWOMASS_LIT(-8.816619493163168, -8.81662)},
        {RFSEA_TWOMASS_LIT(-0.0001496760312656789, -1.4967604e-04), RFSEA_TWOMASS_LIT(0.8442162559558463, 8.442162e-01)},
        {RFSEA_TWOMASS_LIT(1059.3248004287098, 1.0593248e+03), RFSEA_TWOMASS_LIT(-4516.725308758316, -4.516725e+03)},
        {RFSEA_TWOMASS_LIT(-0.09693660919613142, -9.6936606e-02), RFSEA_TWOMASS_LIT(292.15475587570245, 2.9215475e+02)},
        {RFSEA_TWOMASS_LIT(232.2774436749353, 2.3227745e+02), RFSEA_TWOMASS_LIT(1847506.2591184315, 1.8475062e+06)}
    },
    {  /* Bd: input matrix (zero-order hold) */
        {RFSEA_TWOMASS_LIT(0.07787910857557775, 7.787911e-02)},
        {RFSEA_TWOMASS_LIT(-9.912420772040609e-06, -9.912421e-06)},
        {RFSEA_TWOMASS_LIT(155.510583255408, 1.5551059e+02)},
        {RFSEA_TWOMASS_LIT(-0.019786462181386046, -1.9786462e-02)},
        {RFSEA_TWOMASS_LIT(0.0, 0.0)}
    },
    {  /* C: measurement matrix: the innovation e = y - C x */
        {RFSEA_TWOMASS_LIT(1.0, 1.0), RFSEA_TWOMASS_LIT(0.0, 0.0), RFSEA_TWOMASS_LIT(0.0, 0.0), RFSEA_TWOMASS_LIT(0.0, 0.0), RFSEA_TWOMASS_LIT(0.0, 0.0)},
        {RFSEA_TWOMASS_LIT(0.0, 0.0), RFSEA_TWOMASS_LIT(1.0, 1.0), RFSEA_TWOMASS_LIT(0.0, 0.0), RFSEA_TWOMASS_LIT(0.0, 0.0), RFSEA_TWOMASS_LIT(0.0, 0.0)}
    },
    {  /* M: update gain: x[k|k] = x[k|k-1] + M e */
        {RFSEA_TWOMASS_LIT(0.9603718453341855, 9.6037185e-01), RFSEA_TWOMASS_LIT(-3.219571080084471, -3.219571)},
        {RFSEA_TWOMASS_LIT(-4.860919008475525e-05, -4.860919e-05), RFSEA_TWOMASS_LIT(0.5761144406181402, 5.761144e-01)},
        {RFSEA_TWOMASS_LIT(1069.5849282105542, 1.069585e+03), RFSEA_TWOMASS_LIT(-6554.886259226832, -6.554886e+03)},
        {RFSEA_TWOMASS_LIT(-0.1051348757305124, -1.05134875e-01), RFSEA_TWOMASS_LIT(243.76402031600938, 2.4376402e+02)},
        {RFSEA_TWOMASS_LIT(232.2774436749353, 2.3227745e+02), RFSEA_TWOMASS_LIT(1847506.2591184315, 1.8475062e+06)}
    },
    {  /* rest: init_from: x[k|k-1] = rest y */
        {RFSEA_TWOMASS_LIT(1.0, 1.0), RFSEA_TWOMASS_LIT(2.6048036749147516, 2.6048036)},
        {RFSEA_TWOMASS_LIT(0.0, 0.0), RFSEA_TWOMASS_LIT(0.9996725114538053, 9.9967253e-01)},
        {RFSEA_TWOMASS_LIT(0.0, 0.0), RFSEA_TWOMASS_LIT(3894.484987744796, 3.894485e+03)},
        {RFSEA_TWOMASS_LIT(0.0, 0.0), RFSEA_TWOMASS_LIT(-0.4917361899510808, -4.917362e-01)},
        {RFSEA_TWOMASS_LIT(0.0, 0.0), RFSEA_TWOMASS_LIT(141376.1752780751, 1.4137617e+05)}
    },
    {RFSEA_TWOMASS_LIT(674651.8852261009, 6.746519e+05), RFSEA_TWOMASS_LIT(2621.44, 2.62144e+03)},  /* limit: sensor limits: a sample beyond is a fault */
    {RFSEA_TWOMASS_LIT(308861757621590.2, 3.0886177e+14), RFSEA_TWOMASS_LIT(2497340373.6720867, 2.4973404e+09), RFSEA_TWOMASS_LIT(1.5302311828252593e+20, 1.5302311e+20), RFSEA_TWOMASS_LIT(553777129610514.4, 5.5377714e+14), RFSEA_TWOMASS_LIT(2.334163307816828e+22, 2.3341632e+22)}  /* bound_square: squared state bounds: a state beyond is a fault */
};

RFSEA_TWOMASS_INLINE void rfsea_twomass_kfg_init(rfsea_twomass_kf_t *kf)
{
    rfsea_twomass_kf_init(kf);
}

/* every sample within its sensor limit (false for NaN too) */
RFSEA_TWOMASS_INLINE int rfsea_twomass_kfg_within_(const rfsea_twomass_kf_gains_t *gains, const rfsea_twomass_real y_[2])
{
    int j_;
    for (j_ = 0; j_ < 2; ++j_) {
        if (!(y_[j_] <= gains->limit[j_] && y_[j_] >= -gains->limit[j_])) {
            return 0;
        }
    }
    return 1;
}

RFSEA_TWOMASS_INLINE int rfsea_twomass_kfg_finite_(const rfsea_twomass_real y_[2])
{
    int j_;
    for (j_ = 0; j_ < 2; ++j_) {
        if (!RFSEA_TWOMASS_FINITE(y_[j_])) {
            return 0;
        }
    }
    return 1;
}

/* flag samples that within_ refused: beyond a limit, or not finite */
RFSEA_TWOMASS_INLINE void rfsea_twomass_kfg_reject_(rfsea_twomass_kf_t *kf, const rfsea_twomass_real y_[2])
{
    if (rfsea_twomass_kfg_finite_(y_) != 0) {
        kf->status |= RFSEA_TWOMASS_STATUS_RANGE;
    } else {
        kf->status |= RFSEA_TWOMASS_STATUS_MEASUREMENT;
    }
}

/* x = rest y at samples within their limits, else zero; the status is the caller's */
RFSEA_TWOMASS_INLINE void rfsea_twomass_kfg_restart_(rfsea_twomass_kf_t *kf, const rfsea_twomass_kf_gains_t *gains, const rfsea_twomass_real y_[2])
{
    const int within_ = rfsea_twomass_kfg_within_(gains, y_);
    int i_, j_;
    for (i_ = 0; i_ < 5; ++i_) {
        rfsea_twomass_real x_ = RFSEA_TWOMASS_LIT(0.0, 0.0);
        if (within_ != 0) {
            for (j_ = 0; j_ < 2; ++j_) {
                x_ += gains->rest[i_][j_] * y_[j_];
            }
        }
        kf->x[i_] = x_;
    }
}

/* Start at rest at the samples y, as rfsea_twomass_kf_init_from. */
RFSEA_TWOMASS_INLINE void rfsea_twomass_kfg_init_from(rfsea_twomass_kf_t *kf, const rfsea_twomass_kf_gains_t *gains, rfsea_twomass_real theta_m, rfsea_twomass_real x_s)
{
    rfsea_twomass_real y_[2];
    y_[0] = theta_m;
    y_[1] = x_s;
    rfsea_twomass_kf_init(kf);
    if (rfsea_twomass_kfg_within_(gains, y_) == 0) {
        rfsea_twomass_kfg_reject_(kf, y_);   /* on the status 0 of init */
        return;
    }
    rfsea_twomass_kfg_restart_(kf, gains, y_);
}

/* the innovation e = y - C x */
RFSEA_TWOMASS_INLINE void rfsea_twomass_kfg_innovation_(const rfsea_twomass_kf_t *kf, const rfsea_twomass_kf_gains_t *gains, const rfsea_twomass_real y_[2], rfsea_twomass_real e_[2])
{
    int i_, j_;
    for (j_ = 0; j_ < 2; ++j_) {
        rfsea_twomass_real c_ = RFSEA_TWOMASS_LIT(0.0, 0.0);
        for (i_ = 0; i_ < 5; ++i_) {
            c_ += gains->C[j_][i_] * kf->x[i_];
        }
        e_[j_] = y_[j_] - c_;
    }
}

RFSEA_TWOMASS_INLINE rfsea_twomass_real rfsea_twomass_kfg_update_(rfsea_twomass_kf_t *kf, const rfsea_twomass_kf_gains_t *gains, const rfsea_twomass_real y_[2])
{
    rfsea_twomass_real e_[2];
    int i_, j_;
    if (rfsea_twomass_kfg_within_(gains, y_) == 0) {
        rfsea_twomass_kfg_reject_(kf, y_);
        return kf->x[4];
    }
    rfsea_twomass_kfg_innovation_(kf, gains, y_, e_);
    for (i_ = 0; i_ < 5; ++i_) {
        for (j_ = 0; j_ < 2; ++j_) {
            kf->x[i_] += gains->M[i_][j_] * e_[j_];
        }
    }
    return kf->x[4];
}

RFSEA_TWOMASS_INLINE void rfsea_twomass_kfg_predict_(rfsea_twomass_kf_t *kf, const rfsea_twomass_kf_gains_t *gains, const rfsea_twomass_real u_[1])
{
    rfsea_twomass_real x_[5];
    int i_, k_;
    rfsea_twomass_real v_[1];
    for (k_ = 0; k_ < 1; ++k_) {
        v_[k_] = u_[k_];
        if (!RFSEA_TWOMASS_FINITE(v_[k_])) {
            kf->status |= RFSEA_TWOMASS_STATUS_INPUT;
            v_[k_] = RFSEA_TWOMASS_LIT(0.0, 0.0);
        }
    }
    for (i_ = 0; i_ < 5; ++i_) {
        rfsea_twomass_real s_ = RFSEA_TWOMASS_LIT(0.0, 0.0);
        for (k_ = 0; k_ < 5; ++k_) {
            s_ += gains->Ad[i_][k_] * kf->x[k_];
        }
        for (k_ = 0; k_ < 1; ++k_) {
            s_ += gains->Bd[i_][k_] * v_[k_];
        }
        x_[i_] = s_;
    }
    for (i_ = 0; i_ < 5; ++i_) {
        if (!(x_[i_] * x_[i_] <= gains->bound_square[i_])) {
            /* restart at rest at the filtered samples C x[k|k] */
            rfsea_twomass_real y_[2];
            int j_;
            for (j_ = 0; j_ < 2; ++j_) {
                y_[j_] = RFSEA_TWOMASS_LIT(0.0, 0.0);
                for (k_ = 0; k_ < 5; ++k_) {
                    y_[j_] += gains->C[j_][k_] * kf->x[k_];
                }
            }
            rfsea_twomass_kfg_restart_(kf, gains, y_);
            kf->status |= RFSEA_TWOMASS_STATUS_STATE;
            return;
        }
    }
    for (i_ = 0; i_ < 5; ++i_) {
        kf->x[i_] = x_[i_];
    }
}

/* Correct with the samples y[k], as rfsea_twomass_kf_update. */
RFSEA_TWOMASS_INLINE rfsea_twomass_real rfsea_twomass_kfg_update(rfsea_twomass_kf_t *kf, const rfsea_twomass_kf_gains_t *gains, rfsea_twomass_real theta_m, rfsea_twomass_real x_s)
{
    rfsea_twomass_real y_[2];
    y_[0] = theta_m;
    y_[1] = x_s;
    return rfsea_twomass_kfg_update_(kf, gains, y_);
}

/* Propagate to k+1 with the input held over the sample, as rfsea_twomass_kf_predict. */
RFSEA_TWOMASS_INLINE void rfsea_twomass_kfg_predict(rfsea_twomass_kf_t *kf, const rfsea_twomass_kf_gains_t *gains, rfsea_twomass_real tau_m)
{
    rfsea_twomass_real u_[1];
    u_[0] = tau_m;
    rfsea_twomass_kfg_predict_(kf, gains, u_);
}

/* The step's slow path, as rfsea_twomass_kf_step's: rejected samples, or update then predict. */
RFSEA_TWOMASS_INLINE rfsea_twomass_real rfsea_twomass_kfg_step_fault_(rfsea_twomass_kf_t *kf, const rfsea_twomass_kf_gains_t *gains, const rfsea_twomass_real u_[1], const rfsea_twomass_real y_[2])
{
    rfsea_twomass_real estimate_;
    if (rfsea_twomass_kfg_within_(gains, y_) == 0) {
        rfsea_twomass_kfg_reject_(kf, y_);
        estimate_ = kf->x[4];
        rfsea_twomass_kfg_predict_(kf, gains, u_);
        return estimate_;
    }
    estimate_ = rfsea_twomass_kfg_update_(kf, gains, y_);
    rfsea_twomass_kfg_predict_(kf, gains, u_);
    /* only a corrupted state gives an estimate out of its bound: the one at rest instead */
    if (!(estimate_ * estimate_ <= gains->bound_square[4])) {
        return kf->x[4];
    }
    return estimate_;
}

/* Update with y[k], then predict with u[k]; returns the estimate of F_ext at k.
 * Fused: x[k+1|k] = Ad x + AM e + Bd u with e = y - C x, as rfsea_twomass_kf_step. */
RFSEA_TWOMASS_INLINE rfsea_twomass_real rfsea_twomass_kfg_step(rfsea_twomass_kf_t *kf, const rfsea_twomass_kf_gains_t *gains, rfsea_twomass_real tau_m, rfsea_twomass_real theta_m, rfsea_twomass_real x_s)
{
    rfsea_twomass_real u_[1];
    rfsea_twomass_real y_[2], e_[2], x_[5], estimate_;
    int i_, j_, ok_;
    u_[0] = tau_m;
    y_[0] = theta_m;
    y_[1] = x_s;
    rfsea_twomass_kfg_innovation_(kf, gains, y_, e_);
    estimate_ = kf->x[4];
    for (j_ = 0; j_ < 2; ++j_) {
        estimate_ += gains->M[4][j_] * e_[j_];
    }
    ok_ = rfsea_twomass_kfg_within_(gains, y_);
    for (i_ = 0; i_ < 5; ++i_) {
        rfsea_twomass_real s_ = RFSEA_TWOMASS_LIT(0.0, 0.0);
        for (j_ = 0; j_ < 5; ++j_) {
            s_ += gains->Ad[i_][j_] * kf->x[j_];
        }
        for (j_ = 0; j_ < 2; ++j_) {
            s_ += gains->AM[i_][j_] * e_[j_];
        }
        for (j_ = 0; j_ < 1; ++j_) {
            s_ += gains->Bd[i_][j_] * u_[j_];
        }
        /* a non-finite input leaves NaN in the new state, which fails here too */
        if (!(s_ * s_ <= gains->bound_square[i_])) {
            ok_ = 0;
        }
        x_[i_] = s_;
    }
    if (ok_ == 0) {
        return rfsea_twomass_kfg_step_fault_(kf, gains, u_, y_);
    }
    for (i_ = 0; i_ < 5; ++i_) {
        kf->x[i_] = x_[i_];
    }
    return estimate_;
}

/* External force observer: one Q filter per measured signal. */
typedef struct {
    rfsea_twomass_real xi[2][2];
    rfsea_twomass_real estimate[1];
    uint_least8_t status;
} rfsea_twomass_efo_t;

RFSEA_TWOMASS_INLINE void rfsea_twomass_efo_init(rfsea_twomass_efo_t *efo)
{
    efo->xi[0][0] = RFSEA_TWOMASS_LIT(0.0, 0.0);
    efo->xi[0][1] = RFSEA_TWOMASS_LIT(0.0, 0.0);
    efo->xi[1][0] = RFSEA_TWOMASS_LIT(0.0, 0.0);
    efo->xi[1][1] = RFSEA_TWOMASS_LIT(0.0, 0.0);
    efo->estimate[0] = RFSEA_TWOMASS_LIT(0.0, 0.0);
    efo->status = 0u;
}

/* Start at rest at the samples y: every Q filter at its constant signal, the
 * estimate the static one. Samples that are not finite or beyond their limits
 * start from zero, with the flag set. */
RFSEA_TWOMASS_INLINE void rfsea_twomass_efo_init_from(rfsea_twomass_efo_t *efo, rfsea_twomass_real theta_m, rfsea_twomass_real x_s)
{
    rfsea_twomass_efo_init(efo);
    if (!(theta_m <= RFSEA_TWOMASS_LIMIT_THETA_M && theta_m >= -RFSEA_TWOMASS_LIMIT_THETA_M && x_s <= RFSEA_TWOMASS_LIMIT_X_S && x_s >= -RFSEA_TWOMASS_LIMIT_X_S)) {
        efo->status |= (RFSEA_TWOMASS_FINITE(theta_m) && RFSEA_TWOMASS_FINITE(x_s)) ? RFSEA_TWOMASS_STATUS_RANGE : RFSEA_TWOMASS_STATUS_MEASUREMENT;  /* init cleared it */
        return;
    }
    efo->xi[0][0] = RFSEA_TWOMASS_LIT(0.9999999999999993, 1.0) * theta_m;
    efo->xi[1][0] = RFSEA_TWOMASS_LIT(0.9999999999999993, 1.0) * x_s;
    efo->estimate[0] = RFSEA_TWOMASS_LIT(141350.00000000035, 1.4135e+05) * x_s;
}/* The EFO step's slow path, when its one test fails: every sample and state
 * tested on its own; rejected samples, or a restart at rest at the samples
 * when a state left its bounds (a false alarm costs only time). */
RFSEA_TWOMASS_COLD_ rfsea_twomass_real rfsea_twomass_efo_step_fault_(rfsea_twomass_efo_t *efo, rfsea_twomass_real theta_m, rfsea_twomass_real x_s)
{
    if (!(theta_m <= RFSEA_TWOMASS_LIMIT_THETA_M && theta_m >= -RFSEA_TWOMASS_LIMIT_THETA_M && x_s <= RFSEA_TWOMASS_LIMIT_X_S && x_s >= -RFSEA_TWOMASS_LIMIT_X_S)) {
        efo->status |= (RFSEA_TWOMASS_FINITE(theta_m) && RFSEA_TWOMASS_FINITE(x_s)) ? RFSEA_TWOMASS_STATUS_RANGE : RFSEA_TWOMASS_STATUS_MEASUREMENT;
        return efo->estimate[0];
    }
    {
        const rfsea_twomass_real estimate0_ = (-RFSEA_TWOMASS_LIT(1.1767398961654811, 1.1767399) * efo->xi[0][1] + (RFSEA_TWOMASS_LIT(92.2964538720247, 9.2296455e+01) * theta_m - RFSEA_TWOMASS_LIT(92.2964538720247, 9.2296455e+01) * efo->xi[0][0])) + (-RFSEA_TWOMASS_LIT(9181.358545915093, 9.181358e+03) * efo->xi[1][1] + (RFSEA_TWOMASS_LIT(725645.9032016668, 7.256459e+05) * x_s - RFSEA_TWOMASS_LIT(584295.9032016668, 5.842959e+05) * efo->xi[1][0]));
        const rfsea_twomass_real n0_0_ = RFSEA_TWOMASS_LIT(0.0008596618120777663, 8.596618e-04) * efo->xi[0][1] + (RFSEA_TWOMASS_LIT(0.010605652504914027, 1.0605653e-02) * theta_m + RFSEA_TWOMASS_LIT(0.9893943474950859, 9.8939437e-01) * efo->xi[0][0]);
        const rfsea_twomass_real n0_1_ = RFSEA_TWOMASS_LIT(0.7193236241555615, 7.1932364e-01) * efo->xi[0][1] + (RFSEA_TWOMASS_LIT(21.211305009828294, 2.1211306e+01) * theta_m - RFSEA_TWOMASS_LIT(21.211305009828294, 2.1211306e+01) * efo->xi[0][0]);
        const rfsea_twomass_real n1_0_ = RFSEA_TWOMASS_LIT(0.0008596618120777663, 8.596618e-04) * efo->xi[1][1] + (RFSEA_TWOMASS_LIT(0.010605652504914027, 1.0605653e-02) * x_s + RFSEA_TWOMASS_LIT(0.9893943474950859, 9.8939437e-01) * efo->xi[1][0]);
        const rfsea_twomass_real n1_1_ = RFSEA_TWOMASS_LIT(0.7193236241555615, 7.1932364e-01) * efo->xi[1][1] + (RFSEA_TWOMASS_LIT(21.211305009828294, 2.1211306e+01) * x_s - RFSEA_TWOMASS_LIT(21.211305009828294, 2.1211306e+01) * efo->xi[1][0]);
        if (!(n0_0_ * n0_0_ <= RFSEA_TWOMASS_LIT(29129930639304.13, 2.912993e+13) && n0_1_ * n0_1_ <= RFSEA_TWOMASS_LIT(3.9105751480082214e+17, 3.9105753e+17) && n1_0_ * n1_0_ <= RFSEA_TWOMASS_LIT(439804651.1103953, 4.3980464e+08) && n1_1_ * n1_1_ <= RFSEA_TWOMASS_LIT(5904199223496.068, 5.904199e+12))) {
            const uint_least8_t status_ = efo->status | RFSEA_TWOMASS_STATUS_STATE;
            rfsea_twomass_efo_init_from(efo, theta_m, x_s);
            efo->status = status_;
            return efo->estimate[0];
        }
        efo->estimate[0] = estimate0_;
        efo->xi[0][0] = n0_0_;
        efo->xi[0][1] = n0_1_;
        efo->xi[1][0] = n1_0_;
        efo->xi[1][1] = n1_1_;
    }
    return efo->estimate[0];
}

/* Returns the estimate of F_ext at k from the samples y[k]. */
RFSEA_TWOMASS_INLINE rfsea_twomass_real rfsea_twomass_efo_step(rfsea_twomass_efo_t *efo, rfsea_twomass_real theta_m, rfsea_twomass_real x_s)
{
    {
        const rfsea_twomass_real estimate0_ = (-RFSEA_TWOMASS_LIT(1.1767398961654811, 1.1767399) * efo->xi[0][1] + (RFSEA_TWOMASS_LIT(92.2964538720247, 9.2296455e+01) * theta_m - RFSEA_TWOMASS_LIT(92.2964538720247, 9.2296455e+01) * efo->xi[0][0])) + (-RFSEA_TWOMASS_LIT(9181.358545915093, 9.181358e+03) * efo->xi[1][1] + (RFSEA_TWOMASS_LIT(725645.9032016668, 7.256459e+05) * x_s - RFSEA_TWOMASS_LIT(584295.9032016668, 5.842959e+05) * efo->xi[1][0]));
        const rfsea_twomass_real n0_0_ = RFSEA_TWOMASS_LIT(0.0008596618120777663, 8.596618e-04) * efo->xi[0][1] + (RFSEA_TWOMASS_LIT(0.010605652504914027, 1.0605653e-02) * theta_m + RFSEA_TWOMASS_LIT(0.9893943474950859, 9.8939437e-01) * efo->xi[0][0]);
        const rfsea_twomass_real n0_1_ = RFSEA_TWOMASS_LIT(0.7193236241555615, 7.1932364e-01) * efo->xi[0][1] + (RFSEA_TWOMASS_LIT(21.211305009828294, 2.1211306e+01) * theta_m - RFSEA_TWOMASS_LIT(21.211305009828294, 2.1211306e+01) * efo->xi[0][0]);
        const rfsea_twomass_real n1_0_ = RFSEA_TWOMASS_LIT(0.0008596618120777663, 8.596618e-04) * efo->xi[1][1] + (RFSEA_TWOMASS_LIT(0.010605652504914027, 1.0605653e-02) * x_s + RFSEA_TWOMASS_LIT(0.9893943474950859, 9.8939437e-01) * efo->xi[1][0]);
        const rfsea_twomass_real n1_1_ = RFSEA_TWOMASS_LIT(0.7193236241555615, 7.1932364e-01) * efo->xi[1][1] + (RFSEA_TWOMASS_LIT(21.211305009828294, 2.1211306e+01) * x_s - RFSEA_TWOMASS_LIT(21.211305009828294, 2.1211306e+01) * efo->xi[1][0]);
        /* one test on the fast path: every sample within its limit and every
         * new filter state within its bound; the slow path tests each on its own */
        const rfsea_twomass_real test_ = theta_m * RFSEA_TWOMASS_LIT(2.6646233031126e+302, 5.043821e+32) + x_s * RFSEA_TWOMASS_LIT(6.85765508599211e+304, 1.2980741e+35) + n0_0_ * RFSEA_TWOMASS_LIT(3.3307791288907685e+301, 6.3047764e+31) + n0_1_ * RFSEA_TWOMASS_LIT(2.8747179577546977e+299, 5.441506e+29) + n1_0_ * RFSEA_TWOMASS_LIT(8.572068857490184e+303, 1.6225926e+34) + n1_1_ * RFSEA_TWOMASS_LIT(7.398353155870566e+301, 1.400422e+32);
        if (!(RFSEA_TWOMASS_FINITE(test_))) {
            return rfsea_twomass_efo_step_fault_(efo, theta_m, x_s);
        }
        efo->estimate[0] = estimate0_;
        efo->xi[0][0] = n0_0_;
        efo->xi[0][1] = n0_1_;
        efo->xi[1][0] = n1_0_;
        efo->xi[1][1] = n1_1_;
    }
    return efo->estimate[0];
}

#ifdef __cplusplus
}
#endif

#endif /* RFSEA_TWOMASS_OBSERVER_H */
