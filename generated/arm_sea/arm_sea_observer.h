/* arm_sea_observer.h: generated from templates/observer.h.j2 by rfsea-gen 0.1.0.
 * Do not edit: change the topology file and run `rfsea-gen generate arm_sea.toml`.
 *
 * Rotary SEA lifting an arm against gravity, with Coulomb friction on the motor
 * Topology file arm_sea.toml, sha256 38185cffdc1795296d7b5971f29b4940443144a32014f52a9d75bf01c5d574f3
 * Model: nonlinear, linearised about the operating point theta_m = 0 rad,
 * theta_l = 0 rad (held by tau_m = 0 N*m); states, inputs and measurements are
 * deviations from that point; sample time 0.001 s (1000.0 Hz).
 *
 * Observers of the external force:
 *   - a steady-state Kalman filter in filtered (current-estimate) form, on the
 *     augmented model discretised with a zero-order hold on the inputs
 *     (spectral radius of the error dynamics 0.8312208677489643);
 *   - a model-inverse external force observer (EFO) with a critically damped
 *     Q filter of order 2 at 20.0 Hz, discretised by Tustin.
 *   - an extended Kalman filter (EKF) on the nonlinear model itself, in
 *     absolute values: RK4 with 1 sub-step per sample (the fastest mode at
 *     the start is 51.15228944079298 Hz), Jacobians by CasADi's algorithmic
 *     differentiation, the process noise of the Kalman filter for the full
 *     model, one scalar measurement at a time in Joseph form (the measurement
 *     covariance whitened), the covariance stored as its upper triangle
 *     (961 arithmetic operations per step, CasADi's own).
 *
 * State x (SI units):
 *   x[0] theta_m [rad]
 *   x[1] theta_l [rad]
 *   x[2] theta_m_dot [rad/s]
 *   x[3] theta_l_dot [rad/s]
 *   x[4] tau_ext [N*m]
 * Inputs: tau_m [N*m]
 * Measured: theta_m [rad], theta_l [rad]
 * Estimated: tau_ext [N*m]
 *
 * Use:
 *   #define ARM_SEA_REAL float      (optional, before the include: float or double, default double)
 *   #include "arm_sea_observer.h"
 *   arm_sea_kf_t kf;   arm_sea_kf_init_from(&kf, theta_m, theta_l);   (or arm_sea_kf_init(&kf): from zero)
 *   arm_sea_efo_t efo; arm_sea_efo_init_from(&efo, theta_m, theta_l);   (or arm_sea_efo_init(&efo))
 *   every 0.001 s, with the samples of this period and the input held over it:
 *     F_kf  = arm_sea_kf_step(&kf, tau_m, theta_m, theta_l);
 *     F_efo = arm_sea_efo_step(&efo, theta_m, theta_l);
 *     F_ekf = arm_sea_ekf_step(&ekf, tau_m, theta_m, theta_l);
 *       (after arm_sea_ekf_t ekf; arm_sea_ekf_init(&ekf); the EKF takes the absolute
 *       inputs and samples)
 *   (arm_sea_kf_update then arm_sea_kf_predict is the same filter in two calls.)
 *
 * init_from starts at rest at the first samples (the filters' fixed point for
 * constant samples and zero input), so a boot at any position gives no
 * spurious force; init starts from zero.
 *
 * Faults (status flags, they stay set until the next init or init_from):
 *   ARM_SEA_STATUS_MEASUREMENT  a NaN or infinite sample;
 *   ARM_SEA_STATUS_RANGE        a finite sample beyond its sensor's limit
 *                            (ARM_SEA_LIMIT_THETA_M, ARM_SEA_LIMIT_THETA_L);
 *     either way the correction is skipped: the KF estimate is the prediction,
 *     the EFO holds its last estimate;
 *   ARM_SEA_STATUS_INPUT        a non-finite input: replaced by 0;
 *   ARM_SEA_STATUS_STATE        the state left its bounds or became non-finite:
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
 * -mfpu=fpv4-sp-d16 -mfloat-abi=hard -Os (float: no double-precision calls;
 * the EKF calls the float libm functions cosf, sinf, tanhf, so link with -lm).
 * Never build it with -ffast-math: the non-finite test relies on IEEE
 * arithmetic.
 *
 * Portability: C99 and C++ (ARM_SEA_INLINE is static inline), and C90
 * compilers such as Keil ARMCC 5 (ARM_SEA_INLINE falls back to static
 * __inline; define it before the include to choose another). Status words
 * are uint_least8_t (<stdint.h>), the flags u-suffixed constants that fit it.
 *
 * MISRA C:2012 (cppcheck's misra addon, this header alone, float and double):
 * no mandatory and no required finding; advisory ones remain, among them
 * 12.1 operator precedence, 15.5 several returns, 2.5 unused macros, 17.8 a
 * non-finite input replaced in its parameter, 20.10 the ## of ARM_SEA_LIT.
 * MISRA C:2012 deviations:
 *   Rule 5.6 (required): the typedef arm_sea_real is written in both
 *     arm_sea_observer.h and arm_sea_control.h under one guard, so that
 *     either header stands alone; a project that includes them in different
 *     translation units sees two identical definitions of one type.
 */
#ifndef ARM_SEA_OBSERVER_H
#define ARM_SEA_OBSERVER_H

#include <stdint.h>
#include <math.h>

#ifdef __cplusplus
extern "C" {
#endif

#ifndef ARM_SEA_REAL_DEFINED
#define ARM_SEA_REAL_DEFINED
/* The non-finite and range guards need IEEE arithmetic: -ffast-math (or
   -ffinite-math-only) lets the compiler assume every value is finite and
   remove them. */
#if defined(__FAST_MATH__) || (defined(__FINITE_MATH_ONLY__) && __FINITE_MATH_ONLY__)
#error "arm_sea: do not build this header with -ffast-math or -ffinite-math-only: its fault guards need IEEE arithmetic"
#endif
#ifndef ARM_SEA_REAL
#define ARM_SEA_REAL double
#endif
/* The storage class of every function: define it before the include to
   override it. A C90 compiler (Keil ARMCC 5 and the like) has no inline, but
   __inline. */
#ifndef ARM_SEA_INLINE
#if defined(__cplusplus) || (defined(__STDC_VERSION__) && __STDC_VERSION__ >= 199901L)
#define ARM_SEA_INLINE static inline
#else
#define ARM_SEA_INLINE static __inline
#endif
#endif
typedef ARM_SEA_REAL arm_sea_real;

/* Constants carry an f suffix in a float build, so nothing promotes to double. */
#define ARM_SEA_CAT_(a, b) a##b
#define ARM_SEA_CAT(a, b) ARM_SEA_CAT_(a, b)
#define ARM_SEA_KIND_float 1
#define ARM_SEA_KIND_double 2
#if ARM_SEA_CAT(ARM_SEA_KIND_, ARM_SEA_REAL) == 1
#define ARM_SEA_LIT(d, s) ARM_SEA_CAT(s, f)
#elif ARM_SEA_CAT(ARM_SEA_KIND_, ARM_SEA_REAL) == 2
#define ARM_SEA_LIT(d, s) d
#else
#error "ARM_SEA_REAL must be float or double"
#endif
/* true for finite values, false for NaN and infinities (IEEE arithmetic) */
#define ARM_SEA_FINITE(v) ((v) - (v) == (v) - (v))
/* the largest |value| each sensor reports; a sample beyond it is a measurement fault */
#define ARM_SEA_LIMIT_THETA_M ARM_SEA_LIT(823549.6645826427, 8.235497e+05)  /* theta_m [rad] */
#define ARM_SEA_LIMIT_THETA_L ARM_SEA_LIT(51471.85403641517, 5.1471855e+04)  /* theta_l [rad] */
#endif

#define ARM_SEA_TS 0.001  /* sample time, s */
#define ARM_SEA_N_STATES 5
#define ARM_SEA_X_THETA_M 0
#define ARM_SEA_X_THETA_L 1
#define ARM_SEA_X_THETA_M_DOT 2
#define ARM_SEA_X_THETA_L_DOT 3
#define ARM_SEA_X_TAU_EXT 4
#define ARM_SEA_STATUS_MEASUREMENT 1u
#define ARM_SEA_STATUS_INPUT 2u
#define ARM_SEA_STATUS_RANGE 4u
#define ARM_SEA_STATUS_STATE 8u
/* The operating point the Kalman filter and the EFO are linearised about:
 * they read the samples less Y0 and the inputs less U0 (the holding inputs),
 * and their estimate is the force's deviation from the point (zero there). */
#define ARM_SEA_Y0_THETA_M ARM_SEA_LIT(0.0, 0.0)
#define ARM_SEA_Y0_THETA_L ARM_SEA_LIT(0.0, 0.0)
#define ARM_SEA_U0_TAU_M ARM_SEA_LIT(0.0, 0.0)

/* Kalman filter. Between calls x holds x[k|k-1]; after update, x[k|k]. */
typedef struct {
    arm_sea_real x[5];
    uint_least8_t status;
} arm_sea_kf_t;

ARM_SEA_INLINE void arm_sea_kf_init(arm_sea_kf_t *kf)
{
    kf->x[0] = ARM_SEA_LIT(0.0, 0.0);
    kf->x[1] = ARM_SEA_LIT(0.0, 0.0);
    kf->x[2] = ARM_SEA_LIT(0.0, 0.0);
    kf->x[3] = ARM_SEA_LIT(0.0, 0.0);
    kf->x[4] = ARM_SEA_LIT(0.0, 0.0);
    kf->status = 0u;
}

/* Start at rest at the samples y: x[k|k-1] is the filter's fixed point for
 * constant y and zero input, so the next steps see no transient. Samples that
 * are not finite or beyond their limits start from zero, with the flag set. */
ARM_SEA_INLINE void arm_sea_kf_init_from(arm_sea_kf_t *kf, arm_sea_real theta_m, arm_sea_real theta_l)
{
    arm_sea_kf_init(kf);
    if (!(theta_m <= ARM_SEA_LIMIT_THETA_M && theta_m >= -ARM_SEA_LIMIT_THETA_M && theta_l <= ARM_SEA_LIMIT_THETA_L && theta_l >= -ARM_SEA_LIMIT_THETA_L)) {
        kf->status |= (ARM_SEA_FINITE(theta_m) && ARM_SEA_FINITE(theta_l)) ? ARM_SEA_STATUS_RANGE : ARM_SEA_STATUS_MEASUREMENT;  /* init cleared it */
        return;
    }
    kf->x[0] = ARM_SEA_LIT(0.9927817527047739, 9.9278176e-01) * theta_m + ARM_SEA_LIT(0.3609123647613018, 3.6091235e-01) * theta_l;
    kf->x[1] = ARM_SEA_LIT(2.7973882614357697e-08, 2.7973883e-08) * theta_m + ARM_SEA_LIT(0.9999986013058693, 9.999986e-01) * theta_l;
    kf->x[2] = -ARM_SEA_LIT(5.9001524773115, 5.9001527) * theta_m + ARM_SEA_LIT(295.0076238655809, 2.9500763e+02) * theta_l;
    kf->x[3] = -ARM_SEA_LIT(0.0010974871113187442, 1.0974872e-03) * theta_m + ARM_SEA_LIT(0.0548743555657827, 5.4874357e-02) * theta_l;
    kf->x[4] = -ARM_SEA_LIT(6.026219860652567, 6.02622) * theta_m + ARM_SEA_LIT(307.1969930326297, 3.07197e+02) * theta_l;
}

/* Correct with the samples y[k]; returns the estimate of tau_ext at k. */
ARM_SEA_INLINE arm_sea_real arm_sea_kf_update(arm_sea_kf_t *kf, arm_sea_real theta_m, arm_sea_real theta_l)
{
    if (!(theta_m <= ARM_SEA_LIMIT_THETA_M && theta_m >= -ARM_SEA_LIMIT_THETA_M && theta_l <= ARM_SEA_LIMIT_THETA_L && theta_l >= -ARM_SEA_LIMIT_THETA_L)) {
        kf->status |= (ARM_SEA_FINITE(theta_m) && ARM_SEA_FINITE(theta_l)) ? ARM_SEA_STATUS_RANGE : ARM_SEA_STATUS_MEASUREMENT;
        return kf->x[4];
    }
    {
        const arm_sea_real e0_ = theta_m - (kf->x[0]);
        const arm_sea_real e1_ = theta_l - (kf->x[1]);
        kf->x[0] += ARM_SEA_LIT(0.6613471515632716, 6.6134715e-01) * e0_ + ARM_SEA_LIT(0.03422216127944837, 3.422216e-02) * e1_;
        kf->x[1] += ARM_SEA_LIT(0.00013368031749784513, 1.3368031e-04) * e0_ + ARM_SEA_LIT(0.5224672230343164, 5.224672e-01) * e1_;
        kf->x[2] += ARM_SEA_LIT(330.9002150301321, 3.309002e+02) * e0_ + ARM_SEA_LIT(76.47235971088165, 7.647236e+01) * e1_;
        kf->x[3] += ARM_SEA_LIT(0.03823452765401932, 3.823453e-02) * e0_ + ARM_SEA_LIT(190.89767666692603, 1.9089767e+02) * e1_;
        kf->x[4] += ARM_SEA_LIT(0.027368560089161675, 2.736856e-02) * e0_ + ARM_SEA_LIT(7062.0527568965035, 7.0620527e+03) * e1_;
    }
    return kf->x[4];
}

/* Propagate to k+1 with the input held over the sample. */
ARM_SEA_INLINE void arm_sea_kf_predict(arm_sea_kf_t *kf, arm_sea_real tau_m)
{
    if (!ARM_SEA_FINITE(tau_m)) {
        kf->status |= ARM_SEA_STATUS_INPUT;
        tau_m = ARM_SEA_LIT(0.0, 0.0);
    }
    {
        const arm_sea_real x0_ = (ARM_SEA_LIT(3.071814744869894e-05, 3.0718147e-05) * kf->x[3] + ARM_SEA_LIT(3.9024610409229663e-08, 3.902461e-08) * kf->x[4]) + ((ARM_SEA_LIT(0.01495295008613893, 1.495295e-02) * tau_m + ARM_SEA_LIT(0.9982058801373258, 9.982059e-01) * kf->x[0]) + (ARM_SEA_LIT(0.08970576343485398, 8.9705765e-02) * kf->x[1] + ARM_SEA_LIT(0.0008497065667353829, 8.497066e-04) * kf->x[2]));
        const arm_sea_real x1_ = (ARM_SEA_LIT(0.0009996202041013715, 9.996202e-04) * kf->x[3] + ARM_SEA_LIT(2.4994731362925426e-06, 2.499473e-06) * kf->x[4]) + ((ARM_SEA_LIT(3.902461040922965e-08, 3.902461e-08) * tau_m + ARM_SEA_LIT(1.4992155864506146e-05, 1.4992156e-05) * kf->x[0]) + (ARM_SEA_LIT(0.9992356803078944, 9.992357e-01) * kf->x[1] + ARM_SEA_LIT(4.60772211730484e-09, 4.607722e-09) * kf->x[2]));
        const arm_sea_real x2_ = (ARM_SEA_LIT(0.08969808389799179, 8.969808e-02) * kf->x[3] + ARM_SEA_LIT(0.00015359073724349466, 1.5359074e-04) * kf->x[4]) + ((ARM_SEA_LIT(28.32355222451275, 2.8323553e+01) * tau_m - ARM_SEA_LIT(3.39790472251807, 3.3979046) * kf->x[0]) + (ARM_SEA_LIT(169.89433209082407, 1.6989433e+02) * kf->x[1] + ARM_SEA_LIT(0.7146871223699531, 7.146871e-01) * kf->x[2]));
        const arm_sea_real x3_ = (ARM_SEA_LIT(0.9989857752568692, 9.9898577e-01) * kf->x[3] + ARM_SEA_LIT(0.004998101020506858, 4.998101e-03) * kf->x[4]) + ((ARM_SEA_LIT(0.00015359073724349466, 1.5359074e-04) * tau_m + ARM_SEA_LIT(0.029970175234571926, 2.9970175e-02) * kf->x[0]) + (-ARM_SEA_LIT(1.5279275843353, 1.5279276) * kf->x[1] + ARM_SEA_LIT(1.3454712584698771e-05, 1.3454713e-05) * kf->x[2]));
        const arm_sea_real x4_ = kf->x[4];
        if (!(x0_ * x0_ <= ARM_SEA_LIT(90109789272535.23, 9.010979e+13) && x1_ * x1_ <= ARM_SEA_LIT(848136969935.4706, 8.4813696e+11) && x2_ * x2_ <= ARM_SEA_LIT(1.1882645204260594e+19, 1.1882645e+19) && x3_ * x3_ <= ARM_SEA_LIT(1.3137127267013253e+17, 1.3137127e+17) && x4_ * x4_ <= ARM_SEA_LIT(1.547201336464528e+20, 1.5472013e+20))) {
            /* restart at rest at the filtered samples C x[k|k] (the call reads them first) */
            const uint_least8_t status_ = kf->status | ARM_SEA_STATUS_STATE;
            arm_sea_kf_init_from(kf, kf->x[0], kf->x[1]);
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
#define ARM_SEA_COLD_ static __attribute__((__noinline__, __cold__, __unused__))
#else
#define ARM_SEA_COLD_ ARM_SEA_INLINE
#endif

/* The fused step's slow path, when its one test fails: rejected samples, or
 * the same filter in two calls, which replace a non-finite input by 0 and
 * restart a state out of its bounds (a false alarm costs only time). */
ARM_SEA_COLD_ arm_sea_real arm_sea_kf_step_fault_(arm_sea_kf_t *kf, arm_sea_real tau_m, arm_sea_real theta_m, arm_sea_real theta_l)
{
    arm_sea_real estimate_;
    if (!(theta_m <= ARM_SEA_LIMIT_THETA_M && theta_m >= -ARM_SEA_LIMIT_THETA_M && theta_l <= ARM_SEA_LIMIT_THETA_L && theta_l >= -ARM_SEA_LIMIT_THETA_L)) {
        kf->status |= (ARM_SEA_FINITE(theta_m) && ARM_SEA_FINITE(theta_l)) ? ARM_SEA_STATUS_RANGE : ARM_SEA_STATUS_MEASUREMENT;
        estimate_ = kf->x[4];
        arm_sea_kf_predict(kf, tau_m);
        return estimate_;
    }
    estimate_ = arm_sea_kf_update(kf, theta_m, theta_l);
    arm_sea_kf_predict(kf, tau_m);
    /* only a corrupted state gives an estimate out of its bound: the one at rest instead */
    if (!(estimate_ * estimate_ <= ARM_SEA_LIT(1.547201336464528e+20, 1.5472013e+20))) {
        return kf->x[4];
    }
    return estimate_;
}

/* Update with y[k], then predict with u[k]; returns the estimate at k.
 * Fused: x[k+1|k] = Ad x + (Ad M) e + Bd u with e = y - C x. */
ARM_SEA_INLINE arm_sea_real arm_sea_kf_step(arm_sea_kf_t *kf, arm_sea_real tau_m, arm_sea_real theta_m, arm_sea_real theta_l)
{
    arm_sea_real estimate_;
    {
        const arm_sea_real e0_ = theta_m - (kf->x[0]);
        const arm_sea_real e1_ = theta_l - (kf->x[1]);
        const arm_sea_real x0_ = ((ARM_SEA_LIT(0.01495295008613893, 1.495295e-02) * tau_m + ARM_SEA_LIT(0.9982058801373258, 9.982059e-01) * kf->x[0]) + (ARM_SEA_LIT(0.08970576343485398, 8.9705765e-02) * kf->x[1] + ARM_SEA_LIT(0.0008497065667353829, 8.497066e-04) * kf->x[2])) + ((ARM_SEA_LIT(3.071814744869894e-05, 3.0718147e-05) * kf->x[3] + ARM_SEA_LIT(3.9024610409229663e-08, 3.902461e-08) * kf->x[4]) + (ARM_SEA_LIT(0.9413418686046252, 9.413419e-01) * e0_ + ARM_SEA_LIT(0.1521477667892172, 1.5214777e-01) * e1_));
        const arm_sea_real x1_ = ((ARM_SEA_LIT(3.902461040922965e-08, 3.902461e-08) * tau_m + ARM_SEA_LIT(1.4992155864506146e-05, 1.4992156e-05) * kf->x[0]) + (ARM_SEA_LIT(0.9992356803078944, 9.992357e-01) * kf->x[1] + ARM_SEA_LIT(4.60772211730484e-09, 4.607722e-09) * kf->x[2])) + ((ARM_SEA_LIT(0.0009996202041013715, 9.996202e-04) * kf->x[3] + ARM_SEA_LIT(2.4994731362925426e-06, 2.499473e-06) * kf->x[4]) + (ARM_SEA_LIT(0.00018330627213288583, 1.8330627e-04) * e0_ + ARM_SEA_LIT(0.7305453421398445, 7.3054534e-01) * e1_));
        const arm_sea_real x2_ = ((ARM_SEA_LIT(28.32355222451275, 2.8323553e+01) * tau_m - ARM_SEA_LIT(3.39790472251807, 3.3979046) * kf->x[0]) + (ARM_SEA_LIT(169.89433209082407, 1.6989433e+02) * kf->x[1] + ARM_SEA_LIT(0.7146871223699531, 7.146871e-01) * kf->x[2])) + ((ARM_SEA_LIT(0.08969808389799179, 8.969808e-02) * kf->x[3] + ARM_SEA_LIT(0.00015359073724349466, 1.5359074e-04) * kf->x[4]) + (ARM_SEA_LIT(234.2690731576447, 2.3426907e+02) * e0_ + ARM_SEA_LIT(161.50956866293234, 1.6150957e+02) * e1_));
        const arm_sea_real x3_ = ((ARM_SEA_LIT(0.00015359073724349466, 1.5359074e-04) * tau_m + ARM_SEA_LIT(0.029970175234571926, 2.9970175e-02) * kf->x[0]) + (-ARM_SEA_LIT(1.5279275843353, 1.5279276) * kf->x[1] + ARM_SEA_LIT(1.3454712584698771e-05, 1.3454713e-05) * kf->x[2])) + ((ARM_SEA_LIT(0.9989857752568692, 9.9898577e-01) * kf->x[3] + ARM_SEA_LIT(0.004998101020506858, 4.998101e-03) * kf->x[4]) + (ARM_SEA_LIT(0.062401143544236176, 6.2401142e-02) * e0_ + ARM_SEA_LIT(225.20467908676778, 2.2520468e+02) * e1_));
        const arm_sea_real x4_ = ARM_SEA_LIT(7062.0527568965035, 7.0620527e+03) * e1_ + (kf->x[4] + ARM_SEA_LIT(0.027368560089161675, 2.736856e-02) * e0_);
        /* one test on the fast path, after the step: every sample within its limit
         * and every new state within its bound (a non-finite input leaves NaN
         * in the new state); the slow path tests each on its own */
        const arm_sea_real test_ = theta_m * ARM_SEA_LIT(2.1828594099098418e+302, 4.1318984e+32) + theta_l * ARM_SEA_LIT(3.492575055855747e+303, 6.6110374e+33) + x0_ * ARM_SEA_LIT(1.8937802057301587e+301, 3.5847051e+31) + x1_ * ARM_SEA_LIT(1.9520123576993284e+302, 3.694932e+32) + x2_ * ARM_SEA_LIT(5.215056223420939e+298, 9.871493e+28) + x3_ * ARM_SEA_LIT(4.9598136137274005e+299, 9.388349e+29) + x4_ * ARM_SEA_LIT(1.4452472243731956e+298, 2.7356844e+28);
        estimate_ = x4_;  /* a random walk predicts itself: x[k+1|k] = x[k|k] */
        if (!(ARM_SEA_FINITE(test_))) {
            return arm_sea_kf_step_fault_(kf, tau_m, theta_m, theta_l);
        }
        kf->x[0] = x0_;
        kf->x[1] = x1_;
        kf->x[2] = x2_;
        kf->x[3] = x3_;
        kf->x[4] = x4_;
    }
    return estimate_;
}

/* Kalman filter, runtime form: the same filter as arm_sea_kf_step, with its
 * matrices read from a gains struct, so firmware can load gains designed for
 * other parameter values or another sample time without a rebuild
 * (`rfsea-gen gains TOPOLOGY --param NAME=VALUE --sample-time T` prints a
 * arm_sea_kf_gains_t; arm_sea_kf_default_gains is the design above). The
 * state is a arm_sea_kf_t, with the same status flags:
 *   arm_sea_kfg_init_from(&kf, &gains, theta_m, theta_l);   (or arm_sea_kfg_init(&kf))
 *   F_kf = arm_sea_kfg_step(&kf, &gains, tau_m, theta_m, theta_l);
 *   (arm_sea_kfg_update then arm_sea_kfg_predict is the same filter in two calls.)
 * The literal arm_sea_kf_step is the faster: use it when the gains are fixed.
 * A struct from other parameter values is only as good as that design: the
 * same states, inputs and outputs, in the same order. */
typedef struct {
    arm_sea_real Ad[5][5];  /* state transition (zero-order hold) */
    arm_sea_real AM[5][2];  /* fused step's innovation gain, Ad M */
    arm_sea_real Bd[5][1];  /* input matrix (zero-order hold) */
    arm_sea_real C[2][5];  /* measurement matrix: the innovation e = y - C x */
    arm_sea_real M[5][2];  /* update gain: x[k|k] = x[k|k-1] + M e */
    arm_sea_real rest[5][2];  /* init_from: x[k|k-1] = rest y */
    arm_sea_real limit[2];  /* sensor limits: a sample beyond is a fault */
    arm_sea_real bound_square[5];  /* squared state bounds: a state beyond is a fault */
} arm_sea_kf_gains_t;

/* The gains of arm_sea_kf_step, the design of the topology file. */
static const arm_sea_kf_gains_t arm_sea_kf_default_gains = {
    {  /* Ad: state transition (zero-order hold) */
        {ARM_SEA_LIT(0.9982058801373258, 9.982059e-01), ARM_SEA_LIT(0.08970576343485398, 8.9705765e-02), ARM_SEA_LIT(0.0008497065667353829, 8.497066e-04), ARM_SEA_LIT(3.071814744869894e-05, 3.0718147e-05), ARM_SEA_LIT(3.9024610409229663e-08, 3.902461e-08)},
        {ARM_SEA_LIT(1.4992155864506146e-05, 1.4992156e-05), ARM_SEA_LIT(0.9992356803078944, 9.992357e-01), ARM_SEA_LIT(4.60772211730484e-09, 4.607722e-09), ARM_SEA_LIT(0.0009996202041013715, 9.996202e-04), ARM_SEA_LIT(2.4994731362925426e-06, 2.499473e-06)},
        {ARM_SEA_LIT(-3.39790472251807, -3.3979046), ARM_SEA_LIT(169.89433209082407, 1.6989433e+02), ARM_SEA_LIT(0.7146871223699531, 7.146871e-01), ARM_SEA_LIT(0.08969808389799179, 8.969808e-02), ARM_SEA_LIT(0.00015359073724349466, 1.5359074e-04)},
        {ARM_SEA_LIT(0.029970175234571926, 2.9970175e-02), ARM_SEA_LIT(-1.5279275843353, -1.5279276), ARM_SEA_LIT(1.3454712584698771e-05, 1.3454713e-05), ARM_SEA_LIT(0.9989857752568692, 9.9898577e-01), ARM_SEA_LIT(0.004998101020506858, 4.998101e-03)},
        {ARM_SEA_LIT(0.0, 0.0), ARM_SEA_LIT(0.0, 0.0), ARM_SEA_LIT(0.0, 0.0), ARM_SEA_LIT(0.0, 0.0), ARM_SEA_LIT(1.0, 1.0)}
    },
    {  /* AM: fused step's innovation gain, Ad M */
        {ARM_SEA_LIT(0.9413418686046252, 9.413419e-01), ARM_SEA_LIT(0.1521477667892172, 1.5214777e-01)},
        {ARM_SEA_LIT(0.00018330627213288583, 1.8330627e-04), ARM_SEA_LIT(0.7305453421398445, 7.3054534e-01)},
        {ARM_SEA_LIT(234.2690731576447, 2.3426907e+02), ARM_SEA_LIT(161.50956866293234, 1.6150957e+02)},
        {ARM_SEA_LIT(0.062401143544236176, 6.2401142e-02), ARM_SEA_LIT(225.20467908676778, 2.2520468e+02)},
        {ARM_SEA_LIT(0.027368560089161675, 2.736856e-02), ARM_SEA_LIT(7062.0527568965035, 7.0620527e+03)}
    },
    {  /* Bd: input matrix (zero-order hold) */
        {ARM_SEA_LIT(0.01495295008613893, 1.495295e-02)},
        {ARM_SEA_LIT(3.902461040922965e-08, 3.902461e-08)},
        {ARM_SEA_LIT(28.32355222451275, 2.8323553e+01)},
        {ARM_SEA_LIT(0.00015359073724349466, 1.5359074e-04)},
        {ARM_SEA_LIT(0.0, 0.0)}
    },
    {  /* C: measurement matrix: the innovation e = y - C x */
        {ARM_SEA_LIT(1.0, 1.0), ARM_SEA_LIT(0.0, 0.0), ARM_SEA_LIT(0.0, 0.0), ARM_SEA_LIT(0.0, 0.0), ARM_SEA_LIT(0.0, 0.0)},
        {ARM_SEA_LIT(0.0, 0.0), ARM_SEA_LIT(1.0, 1.0), ARM_SEA_LIT(0.0, 0.0), ARM_SEA_LIT(0.0, 0.0), ARM_SEA_LIT(0.0, 0.0)}
    },
    {  /* M: update gain: x[k|k] = x[k|k-1] + M e */
        {ARM_SEA_LIT(0.6613471515632716, 6.6134715e-01), ARM_SEA_LIT(0.03422216127944837, 3.422216e-02)},
        {ARM_SEA_LIT(0.00013368031749784513, 1.3368031e-04), ARM_SEA_LIT(0.5224672230343164, 5.224672e-01)},
        {ARM_SEA_LIT(330.9002150301321, 3.309002e+02), ARM_SEA_LIT(76.47235971088165, 7.647236e+01)},
        {ARM_SEA_LIT(0.03823452765401932, 3.823453e-02), ARM_SEA_LIT(190.89767666692603, 1.9089767e+02)},
        {ARM_SEA_LIT(0.027368560089161675, 2.736856e-02), ARM_SEA_LIT(7062.0527568965035, 7.0620527e+03)}
    },
    {  /* rest: init_from: x[k|k-1] = rest y */
        {ARM_SEA_LIT(0.9927817527047739, 9.9278176e-01), ARM_SEA_LIT(0.3609123647613018, 3.6091235e-01)},
        {ARM_SEA_LIT(2.7973882614357697e-08, 2.7973883e-08), ARM_SEA_LIT(0.9999986013058693, 9.999986e-01)},
        {ARM_SEA_LIT(-5.9001524773115, -5.9001527), ARM_SEA_LIT(295.0076238655809, 2.9500763e+02)},
        {ARM_SEA_LIT(-0.0010974871113187442, -1.0974872e-03), ARM_SEA_LIT(0.0548743555657827, 5.4874357e-02)},
        {ARM_SEA_LIT(-6.026219860652567, -6.02622), ARM_SEA_LIT(307.1969930326297, 3.07197e+02)}
    },
    {ARM_SEA_LIT(823549.6645826427, 8.235497e+05), ARM_SEA_LIT(51471.85403641517, 5.1471855e+04)},  /* limit: sensor limits: a sample beyond is a fault */
    {ARM_SEA_LIT(90109789272535.23, 9.010979e+13), ARM_SEA_LIT(848136969935.4706, 8.4813696e+11), ARM_SEA_LIT(1.1882645204260594e+19, 1.1882645e+19), ARM_SEA_LIT(1.3137127267013253e+17, 1.3137127e+17), ARM_SEA_LIT(1.547201336464528e+20, 1.5472013e+20)}  /* bound_square: squared state bounds: a state beyond is a fault */
};

ARM_SEA_INLINE void arm_sea_kfg_init(arm_sea_kf_t *kf)
{
    arm_sea_kf_init(kf);
}

/* every sample within its sensor limit (false for NaN too) */
ARM_SEA_INLINE int arm_sea_kfg_within_(const arm_sea_kf_gains_t *gains, const arm_sea_real y_[2])
{
    int j_;
    for (j_ = 0; j_ < 2; ++j_) {
        if (!(y_[j_] <= gains->limit[j_] && y_[j_] >= -gains->limit[j_])) {
            return 0;
        }
    }
    return 1;
}

ARM_SEA_INLINE int arm_sea_kfg_finite_(const arm_sea_real y_[2])
{
    int j_;
    for (j_ = 0; j_ < 2; ++j_) {
        if (!ARM_SEA_FINITE(y_[j_])) {
            return 0;
        }
    }
    return 1;
}

/* flag samples that within_ refused: beyond a limit, or not finite */
ARM_SEA_INLINE void arm_sea_kfg_reject_(arm_sea_kf_t *kf, const arm_sea_real y_[2])
{
    if (arm_sea_kfg_finite_(y_) != 0) {
        kf->status |= ARM_SEA_STATUS_RANGE;
    } else {
        kf->status |= ARM_SEA_STATUS_MEASUREMENT;
    }
}

/* x = rest y at samples within their limits, else zero; the status is the caller's */
ARM_SEA_INLINE void arm_sea_kfg_restart_(arm_sea_kf_t *kf, const arm_sea_kf_gains_t *gains, const arm_sea_real y_[2])
{
    const int within_ = arm_sea_kfg_within_(gains, y_);
    int i_, j_;
    for (i_ = 0; i_ < 5; ++i_) {
        arm_sea_real x_ = ARM_SEA_LIT(0.0, 0.0);
        if (within_ != 0) {
            for (j_ = 0; j_ < 2; ++j_) {
                x_ += gains->rest[i_][j_] * y_[j_];
            }
        }
        kf->x[i_] = x_;
    }
}

/* Start at rest at the samples y, as arm_sea_kf_init_from. */
ARM_SEA_INLINE void arm_sea_kfg_init_from(arm_sea_kf_t *kf, const arm_sea_kf_gains_t *gains, arm_sea_real theta_m, arm_sea_real theta_l)
{
    arm_sea_real y_[2];
    y_[0] = theta_m;
    y_[1] = theta_l;
    arm_sea_kf_init(kf);
    if (arm_sea_kfg_within_(gains, y_) == 0) {
        arm_sea_kfg_reject_(kf, y_);   /* on the status 0 of init */
        return;
    }
    arm_sea_kfg_restart_(kf, gains, y_);
}

/* the innovation e = y - C x */
ARM_SEA_INLINE void arm_sea_kfg_innovation_(const arm_sea_kf_t *kf, const arm_sea_kf_gains_t *gains, const arm_sea_real y_[2], arm_sea_real e_[2])
{
    int i_, j_;
    for (j_ = 0; j_ < 2; ++j_) {
        arm_sea_real c_ = ARM_SEA_LIT(0.0, 0.0);
        for (i_ = 0; i_ < 5; ++i_) {
            c_ += gains->C[j_][i_] * kf->x[i_];
        }
        e_[j_] = y_[j_] - c_;
    }
}

ARM_SEA_INLINE arm_sea_real arm_sea_kfg_update_(arm_sea_kf_t *kf, const arm_sea_kf_gains_t *gains, const arm_sea_real y_[2])
{
    arm_sea_real e_[2];
    int i_, j_;
    if (arm_sea_kfg_within_(gains, y_) == 0) {
        arm_sea_kfg_reject_(kf, y_);
        return kf->x[4];
    }
    arm_sea_kfg_innovation_(kf, gains, y_, e_);
    for (i_ = 0; i_ < 5; ++i_) {
        for (j_ = 0; j_ < 2; ++j_) {
            kf->x[i_] += gains->M[i_][j_] * e_[j_];
        }
    }
    return kf->x[4];
}

ARM_SEA_INLINE void arm_sea_kfg_predict_(arm_sea_kf_t *kf, const arm_sea_kf_gains_t *gains, const arm_sea_real u_[1])
{
    arm_sea_real x_[5];
    int i_, k_;
    arm_sea_real v_[1];
    for (k_ = 0; k_ < 1; ++k_) {
        v_[k_] = u_[k_];
        if (!ARM_SEA_FINITE(v_[k_])) {
            kf->status |= ARM_SEA_STATUS_INPUT;
            v_[k_] = ARM_SEA_LIT(0.0, 0.0);
        }
    }
    for (i_ = 0; i_ < 5; ++i_) {
        arm_sea_real s_ = ARM_SEA_LIT(0.0, 0.0);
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
            arm_sea_real y_[2];
            int j_;
            for (j_ = 0; j_ < 2; ++j_) {
                y_[j_] = ARM_SEA_LIT(0.0, 0.0);
                for (k_ = 0; k_ < 5; ++k_) {
                    y_[j_] += gains->C[j_][k_] * kf->x[k_];
                }
            }
            arm_sea_kfg_restart_(kf, gains, y_);
            kf->status |= ARM_SEA_STATUS_STATE;
            return;
        }
    }
    for (i_ = 0; i_ < 5; ++i_) {
        kf->x[i_] = x_[i_];
    }
}

/* Correct with the samples y[k], as arm_sea_kf_update. */
ARM_SEA_INLINE arm_sea_real arm_sea_kfg_update(arm_sea_kf_t *kf, const arm_sea_kf_gains_t *gains, arm_sea_real theta_m, arm_sea_real theta_l)
{
    arm_sea_real y_[2];
    y_[0] = theta_m;
    y_[1] = theta_l;
    return arm_sea_kfg_update_(kf, gains, y_);
}

/* Propagate to k+1 with the input held over the sample, as arm_sea_kf_predict. */
ARM_SEA_INLINE void arm_sea_kfg_predict(arm_sea_kf_t *kf, const arm_sea_kf_gains_t *gains, arm_sea_real tau_m)
{
    arm_sea_real u_[1];
    u_[0] = tau_m;
    arm_sea_kfg_predict_(kf, gains, u_);
}

/* The step's slow path, as arm_sea_kf_step's: rejected samples, or update then predict. */
ARM_SEA_INLINE arm_sea_real arm_sea_kfg_step_fault_(arm_sea_kf_t *kf, const arm_sea_kf_gains_t *gains, const arm_sea_real u_[1], const arm_sea_real y_[2])
{
    arm_sea_real estimate_;
    if (arm_sea_kfg_within_(gains, y_) == 0) {
        arm_sea_kfg_reject_(kf, y_);
        estimate_ = kf->x[4];
        arm_sea_kfg_predict_(kf, gains, u_);
        return estimate_;
    }
    estimate_ = arm_sea_kfg_update_(kf, gains, y_);
    arm_sea_kfg_predict_(kf, gains, u_);
    /* only a corrupted state gives an estimate out of its bound: the one at rest instead */
    if (!(estimate_ * estimate_ <= gains->bound_square[4])) {
        return kf->x[4];
    }
    return estimate_;
}

/* Update with y[k], then predict with u[k]; returns the estimate of tau_ext at k.
 * Fused: x[k+1|k] = Ad x + AM e + Bd u with e = y - C x, as arm_sea_kf_step. */
ARM_SEA_INLINE arm_sea_real arm_sea_kfg_step(arm_sea_kf_t *kf, const arm_sea_kf_gains_t *gains, arm_sea_real tau_m, arm_sea_real theta_m, arm_sea_real theta_l)
{
    arm_sea_real u_[1];
    arm_sea_real y_[2], e_[2], x_[5], estimate_;
    int i_, j_, ok_;
    u_[0] = tau_m;
    y_[0] = theta_m;
    y_[1] = theta_l;
    arm_sea_kfg_innovation_(kf, gains, y_, e_);
    estimate_ = kf->x[4];
    for (j_ = 0; j_ < 2; ++j_) {
        estimate_ += gains->M[4][j_] * e_[j_];
    }
    ok_ = arm_sea_kfg_within_(gains, y_);
    for (i_ = 0; i_ < 5; ++i_) {
        arm_sea_real s_ = ARM_SEA_LIT(0.0, 0.0);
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
        return arm_sea_kfg_step_fault_(kf, gains, u_, y_);
    }
    for (i_ = 0; i_ < 5; ++i_) {
        kf->x[i_] = x_[i_];
    }
    return estimate_;
}

/* Extended Kalman filter on the nonlinear model, in absolute values (not
 * deviations): RK4, 1 sub-step per sample, Jacobians by CasADi's
 * algorithmic differentiation, scalar measurement updates in Joseph form
 * (see the header's first comment). Between calls x holds x[k|k-1] and P
 * the upper triangle of its covariance, row by row; after update, x[k|k]. */
#define ARM_SEA_EKF_N_STATES 5
#define ARM_SEA_EKF_N_COVARIANCE 15
#define ARM_SEA_EKF_X_THETA_M 0
#define ARM_SEA_EKF_X_THETA_L 1
#define ARM_SEA_EKF_X_THETA_M_DOT 2
#define ARM_SEA_EKF_X_THETA_L_DOT 3
#define ARM_SEA_EKF_X_TAU_EXT 4

/* libm in the filter's precision: float functions in a float build (C99 and
 * C++), so nothing is promoted to double; C90 has only the double ones. */
#if ARM_SEA_CAT(ARM_SEA_KIND_, ARM_SEA_REAL) == 1 && (defined(__cplusplus) || (defined(__STDC_VERSION__) && __STDC_VERSION__ >= 199901L))
#define ARM_SEA_COS_(a) cosf(a)
#define ARM_SEA_SIN_(a) sinf(a)
#define ARM_SEA_TANH_(a) tanhf(a)
#elif ARM_SEA_CAT(ARM_SEA_KIND_, ARM_SEA_REAL) == 1
#define ARM_SEA_COS_(a) ((float)cos((double)(a)))
#define ARM_SEA_SIN_(a) ((float)sin((double)(a)))
#define ARM_SEA_TANH_(a) ((float)tanh((double)(a)))
#else
#define ARM_SEA_COS_(a) cos(a)
#define ARM_SEA_SIN_(a) sin(a)
#define ARM_SEA_TANH_(a) tanh(a)
#endif

typedef struct {
    arm_sea_real x[5];
    arm_sea_real P[15];
    uint_least8_t status;
} arm_sea_ekf_t;

/* 1u when x_ and p_ (x and P packed) are a state of the filter: every state within its
 * bound about the start, every variance in (0, bound^2], every covariance
 * within twice the geometric mean of its variances; 0u otherwise (NaN too).
 * Tested after predict, and before update for memory corrupted between calls. */
ARM_SEA_INLINE uint_least8_t arm_sea_ekf_valid_(const arm_sea_real *x_, const arm_sea_real *p_)
{
    return (x_[0] * x_[0] <= ARM_SEA_LIT(90108392848709.78, 9.010839e+13)
            && x_[1] * x_[1] <= ARM_SEA_LIT(848136763673.0073, 8.4813677e+11)
            && x_[2] * x_[2] <= ARM_SEA_LIT(1.1884733951748819e+19, 1.1884734e+19)
            && x_[3] * x_[3] <= ARM_SEA_LIT(1.3137134704618709e+17, 1.3137135e+17)
            && x_[4] * x_[4] <= ARM_SEA_LIT(1.5472029984096738e+20, 1.547203e+20)
            && p_[0] > ARM_SEA_LIT(0.0, 0.0) && p_[0] <= ARM_SEA_LIT(90108392848709.78, 9.010839e+13)
            && p_[1] * p_[1] <= ARM_SEA_LIT(4.0, 4.0) * p_[0] * p_[5]
            && p_[2] * p_[2] <= ARM_SEA_LIT(4.0, 4.0) * p_[0] * p_[9]
            && p_[3] * p_[3] <= ARM_SEA_LIT(4.0, 4.0) * p_[0] * p_[12]
            && p_[4] * p_[4] <= ARM_SEA_LIT(4.0, 4.0) * p_[0] * p_[14]
            && p_[5] > ARM_SEA_LIT(0.0, 0.0) && p_[5] <= ARM_SEA_LIT(848136763673.0073, 8.4813677e+11)
            && p_[6] * p_[6] <= ARM_SEA_LIT(4.0, 4.0) * p_[5] * p_[9]
            && p_[7] * p_[7] <= ARM_SEA_LIT(4.0, 4.0) * p_[5] * p_[12]
            && p_[8] * p_[8] <= ARM_SEA_LIT(4.0, 4.0) * p_[5] * p_[14]
            && p_[9] > ARM_SEA_LIT(0.0, 0.0) && p_[9] <= ARM_SEA_LIT(1.1884733951748819e+19, 1.1884734e+19)
            && p_[10] * p_[10] <= ARM_SEA_LIT(4.0, 4.0) * p_[9] * p_[12]
            && ARM_SEA_FINITE(p_[11]) && p_[11] * p_[11] <= ARM_SEA_LIT(4.0, 4.0) * p_[9] * p_[14]
            && p_[12] > ARM_SEA_LIT(0.0, 0.0) && p_[12] <= ARM_SEA_LIT(1.3137134704618709e+17, 1.3137135e+17)
            && p_[13] * p_[13] <= ARM_SEA_LIT(4.0, 4.0) * p_[12] * p_[14]
            && p_[14] > ARM_SEA_LIT(0.0, 0.0) && p_[14] <= ARM_SEA_LIT(1.5472029984096738e+20, 1.547203e+20)) ? 1u : 0u;
}

/* Start at the operating point at rest, with the linearised filter's steady
 * covariance there:
 *   every state zero. */
ARM_SEA_INLINE void arm_sea_ekf_init(arm_sea_ekf_t *ekf)
{
    ekf->x[0] = ARM_SEA_LIT(0.0, 0.0);
    ekf->x[1] = ARM_SEA_LIT(0.0, 0.0);
    ekf->x[2] = ARM_SEA_LIT(0.0, 0.0);
    ekf->x[3] = ARM_SEA_LIT(0.0, 0.0);
    ekf->x[4] = ARM_SEA_LIT(0.0, 0.0);
    ekf->P[0] = ARM_SEA_LIT(2.3933258823532785e-08, 2.3933259e-08);
    ekf->P[1] = ARM_SEA_LIT(1.0131042869676115e-11, 1.0131043e-11);
    ekf->P[2] = ARM_SEA_LIT(1.1976337421039225e-05, 1.1976337e-05);
    ekf->P[3] = ARM_SEA_LIT(3.3180132972773412e-09, 3.3180132e-09);
    ekf->P[4] = ARM_SEA_LIT(7.255059710113873e-08, 7.25506e-08);
    ekf->P[5] = ARM_SEA_LIT(5.238150997094096e-11, 5.238151e-11);
    ekf->P[6] = ARM_SEA_LIT(1.1018214446777115e-08, 1.1018215e-08);
    ekf->P[7] = ARM_SEA_LIT(1.9138908835296813e-08, 1.913891e-08);
    ekf->P[8] = ARM_SEA_LIT(7.080091510912855e-07, 7.0800917e-07);
    ekf->P[9] = ARM_SEA_LIT(0.0123780042406635, 1.2378004e-02);
    ekf->P[10] = ARM_SEA_LIT(3.6929824102230466e-06, 3.6929823e-06);
    ekf->P[11] = ARM_SEA_LIT(0.00011521515327685909, 1.1521515e-04);
    ekf->P[12] = ARM_SEA_LIT(9.437693143068856e-06, 9.437693e-06);
    ekf->P[13] = ARM_SEA_LIT(0.00043953492288749353, 4.3953492e-04);
    ekf->P[14] = ARM_SEA_LIT(0.029706880502433353, 2.970688e-02);
    ekf->status = 0u;
}

/* Correct with the samples y[k], one scalar at a time in Joseph form; returns
 * the estimate of tau_ext at k. Rejected samples skip the correction; a
 * state or covariance out of its bounds (corrupted memory) restarts the
 * filter first, with ARM_SEA_STATUS_STATE. */
ARM_SEA_INLINE arm_sea_real arm_sea_ekf_update(arm_sea_ekf_t *ekf, arm_sea_real theta_m, arm_sea_real theta_l)
{
    /* a state or covariance corrupted since the last predict: restart first */
    if (arm_sea_ekf_valid_(ekf->x, ekf->P) == 0u) {
        const uint_least8_t status_ = ekf->status | ARM_SEA_STATUS_STATE;
        arm_sea_ekf_init(ekf);
        ekf->status = status_;
    }
    if (!(theta_m <= ARM_SEA_LIMIT_THETA_M && theta_m >= -ARM_SEA_LIMIT_THETA_M && theta_l <= ARM_SEA_LIMIT_THETA_L && theta_l >= -ARM_SEA_LIMIT_THETA_L)) {
        ekf->status |= (ARM_SEA_FINITE(theta_m) && ARM_SEA_FINITE(theta_l)) ? ARM_SEA_STATUS_RANGE : ARM_SEA_STATUS_MEASUREMENT;
        return ekf->x[4];
    }
    {
        arm_sea_real w0_;
        arm_sea_real w1_;
        arm_sea_real w2_;
        arm_sea_real w3_;
        arm_sea_real w4_;
        arm_sea_real w5_;
        arm_sea_real w6_;
        arm_sea_real w7_;
        arm_sea_real w8_;
        arm_sea_real w9_;
        arm_sea_real w10_;
        arm_sea_real w11_;
        arm_sea_real w12_;
        arm_sea_real w13_;
        arm_sea_real w14_;
        arm_sea_real w15_;
        arm_sea_real w16_;
        arm_sea_real w17_;
        arm_sea_real w18_;
        arm_sea_real w19_;
        arm_sea_real w20_;
        arm_sea_real w21_;
        arm_sea_real w22_;
        arm_sea_real w23_;
        arm_sea_real w24_;
        arm_sea_real w25_;
        arm_sea_real w26_;
        arm_sea_real w27_;
        arm_sea_real w28_;
        arm_sea_real w29_;
        arm_sea_real w30_;
        arm_sea_real w31_;
        arm_sea_real w32_;
        arm_sea_real w33_;
        arm_sea_real w34_;
        arm_sea_real w35_;
        arm_sea_real w36_;
        arm_sea_real w37_;
        arm_sea_real xn_[5];
        arm_sea_real Pn_[15];
        w0_ = ekf->x[0];
        w1_ = ARM_SEA_LIT(9032.972622590642, 9.032973e+03);
        w2_ = ekf->P[0];
        w3_ = w1_ * w2_;
        w4_ = ARM_SEA_LIT(81594594.40047206, 8.159459e+07);
        w4_ = w4_ * w2_;
        w5_ = ARM_SEA_LIT(1.0, 1.0);
        w4_ = w4_ + w5_;
        w3_ = w3_ / w4_;
        w6_ = theta_m;
        w6_ = w6_ - w0_;
        w6_ = w1_ * w6_;
        w7_ = w3_ * w6_;
        w0_ = w0_ + w7_;
        w7_ = ARM_SEA_LIT(144527.56196145026, 1.4452756e+05);
        w8_ = w1_ * w3_;
        w8_ = w5_ - w8_;
        w9_ = ekf->P[1];
        w10_ = w8_ * w9_;
        w11_ = w8_ * w2_;
        w12_ = w1_ * w9_;
        w12_ = w12_ / w4_;
        w13_ = w1_ * w12_;
        w14_ = w11_ * w13_;
        w10_ = w10_ - w14_;
        w14_ = w3_ * w12_;
        w10_ = w10_ + w14_;
        w14_ = w7_ * w10_;
        w15_ = ARM_SEA_LIT(20888216166.520847, 2.0888216e+10);
        w16_ = ekf->P[5];
        w17_ = w13_ * w9_;
        w16_ = w16_ - w17_;
        w17_ = w13_ * w2_;
        w17_ = w9_ - w17_;
        w18_ = w17_ * w13_;
        w16_ = w16_ - w18_;
        w18_ = w12_ * w12_;
        w16_ = w16_ + w18_;
        w15_ = w15_ * w16_;
        w15_ = w15_ + w5_;
        w14_ = w14_ / w15_;
        w18_ = theta_l;
        w19_ = ekf->x[1];
        w18_ = w18_ - w19_;
        w18_ = w7_ * w18_;
        w20_ = w12_ * w6_;
        w21_ = w7_ * w20_;
        w18_ = w18_ - w21_;
        w21_ = w14_ * w18_;
        w0_ = w0_ + w21_;
        xn_[0] = w0_;
        w19_ = w19_ + w20_;
        w20_ = w7_ * w16_;
        w20_ = w20_ / w15_;
        w0_ = w20_ * w18_;
        w19_ = w19_ + w0_;
        xn_[1] = w19_;
        w19_ = ekf->x[2];
        w0_ = ekf->P[2];
        w21_ = w1_ * w0_;
        w21_ = w21_ / w4_;
        w22_ = w21_ * w6_;
        w19_ = w19_ + w22_;
        w22_ = ekf->P[6];
        w23_ = w1_ * w21_;
        w24_ = w23_ * w9_;
        w24_ = w22_ - w24_;
        w25_ = w23_ * w2_;
        w25_ = w0_ - w25_;
        w26_ = w25_ * w13_;
        w24_ = w24_ - w26_;
        w26_ = w21_ * w12_;
        w24_ = w24_ + w26_;
        w26_ = w7_ * w24_;
        w26_ = w26_ / w15_;
        w27_ = w26_ * w18_;
        w19_ = w19_ + w27_;
        xn_[2] = w19_;
        w19_ = ekf->x[3];
        w27_ = ekf->P[3];
        w28_ = w1_ * w27_;
        w28_ = w28_ / w4_;
        w29_ = w28_ * w6_;
        w19_ = w19_ + w29_;
        w29_ = ekf->P[7];
        w30_ = w1_ * w28_;
        w31_ = w30_ * w9_;
        w31_ = w29_ - w31_;
        w32_ = w30_ * w2_;
        w32_ = w27_ - w32_;
        w33_ = w32_ * w13_;
        w31_ = w31_ - w33_;
        w33_ = w28_ * w12_;
        w31_ = w31_ + w33_;
        w33_ = w7_ * w31_;
        w33_ = w33_ / w15_;
        w34_ = w33_ * w18_;
        w19_ = w19_ + w34_;
        xn_[3] = w19_;
        w19_ = ekf->x[4];
        w34_ = ekf->P[4];
        w35_ = w1_ * w34_;
        w35_ = w35_ / w4_;
        w6_ = w35_ * w6_;
        w19_ = w19_ + w6_;
        w6_ = ekf->P[8];
        w1_ = w1_ * w35_;
        w9_ = w1_ * w9_;
        w9_ = w6_ - w9_;
        w2_ = w1_ * w2_;
        w2_ = w34_ - w2_;
        w4_ = w2_ * w13_;
        w9_ = w9_ - w4_;
        w4_ = w35_ * w12_;
        w9_ = w9_ + w4_;
        w4_ = w7_ * w9_;
        w4_ = w4_ / w15_;
        w18_ = w4_ * w18_;
        w19_ = w19_ + w18_;
        xn_[4] = w19_;
        w19_ = w11_ * w8_;
        w18_ = w3_ * w3_;
        w19_ = w19_ + w18_;
        w18_ = w7_ * w14_;
        w15_ = w17_ * w8_;
        w36_ = w12_ * w3_;
        w15_ = w15_ + w36_;
        w15_ = w18_ * w15_;
        w19_ = w19_ - w15_;
        w15_ = w18_ * w16_;
        w10_ = w10_ - w15_;
        w15_ = w10_ * w18_;
        w19_ = w19_ - w15_;
        w15_ = w14_ * w14_;
        w19_ = w19_ + w15_;
        Pn_[0] = w19_;
        w19_ = w7_ * w20_;
        w5_ = w5_ - w19_;
        w19_ = w10_ * w5_;
        w15_ = w14_ * w20_;
        w19_ = w19_ + w15_;
        Pn_[1] = w19_;
        w19_ = w8_ * w0_;
        w15_ = w11_ * w23_;
        w19_ = w19_ - w15_;
        w15_ = w3_ * w21_;
        w19_ = w19_ + w15_;
        w15_ = w13_ * w0_;
        w22_ = w22_ - w15_;
        w15_ = w17_ * w23_;
        w22_ = w22_ - w15_;
        w15_ = w12_ * w21_;
        w22_ = w22_ + w15_;
        w15_ = w18_ * w22_;
        w19_ = w19_ - w15_;
        w15_ = w7_ * w26_;
        w36_ = w10_ * w15_;
        w19_ = w19_ - w36_;
        w36_ = w14_ * w26_;
        w19_ = w19_ + w36_;
        Pn_[2] = w19_;
        w19_ = w8_ * w27_;
        w36_ = w11_ * w30_;
        w19_ = w19_ - w36_;
        w36_ = w3_ * w28_;
        w19_ = w19_ + w36_;
        w36_ = w13_ * w27_;
        w29_ = w29_ - w36_;
        w36_ = w17_ * w30_;
        w29_ = w29_ - w36_;
        w36_ = w12_ * w28_;
        w29_ = w29_ + w36_;
        w36_ = w18_ * w29_;
        w19_ = w19_ - w36_;
        w36_ = w7_ * w33_;
        w37_ = w10_ * w36_;
        w19_ = w19_ - w37_;
        w37_ = w14_ * w33_;
        w19_ = w19_ + w37_;
        Pn_[3] = w19_;
        w8_ = w8_ * w34_;
        w11_ = w11_ * w1_;
        w8_ = w8_ - w11_;
        w3_ = w3_ * w35_;
        w8_ = w8_ + w3_;
        w13_ = w13_ * w34_;
        w6_ = w6_ - w13_;
        w17_ = w17_ * w1_;
        w6_ = w6_ - w17_;
        w12_ = w12_ * w35_;
        w6_ = w6_ + w12_;
        w18_ = w18_ * w6_;
        w8_ = w8_ - w18_;
        w7_ = w7_ * w4_;
        w10_ = w10_ * w7_;
        w8_ = w8_ - w10_;
        w14_ = w14_ * w4_;
        w8_ = w8_ + w14_;
        Pn_[4] = w8_;
        w8_ = w5_ * w16_;
        w14_ = w8_ * w5_;
        w10_ = w20_ * w20_;
        w14_ = w14_ + w10_;
        Pn_[5] = w14_;
        w14_ = w5_ * w22_;
        w10_ = w8_ * w15_;
        w14_ = w14_ - w10_;
        w10_ = w20_ * w26_;
        w14_ = w14_ + w10_;
        Pn_[6] = w14_;
        w14_ = w5_ * w29_;
        w10_ = w8_ * w36_;
        w14_ = w14_ - w10_;
        w10_ = w20_ * w33_;
        w14_ = w14_ + w10_;
        Pn_[7] = w14_;
        w5_ = w5_ * w6_;
        w8_ = w8_ * w7_;
        w5_ = w5_ - w8_;
        w20_ = w20_ * w4_;
        w5_ = w5_ + w20_;
        Pn_[8] = w5_;
        w5_ = ekf->P[9];
        w0_ = w23_ * w0_;
        w5_ = w5_ - w0_;
        w0_ = w25_ * w23_;
        w5_ = w5_ - w0_;
        w0_ = w21_ * w21_;
        w5_ = w5_ + w0_;
        w22_ = w15_ * w22_;
        w5_ = w5_ - w22_;
        w22_ = w15_ * w16_;
        w24_ = w24_ - w22_;
        w22_ = w24_ * w15_;
        w5_ = w5_ - w22_;
        w22_ = w26_ * w26_;
        w5_ = w5_ + w22_;
        Pn_[9] = w5_;
        w5_ = ekf->P[10];
        w22_ = w23_ * w27_;
        w5_ = w5_ - w22_;
        w22_ = w25_ * w30_;
        w5_ = w5_ - w22_;
        w22_ = w21_ * w28_;
        w5_ = w5_ + w22_;
        w22_ = w15_ * w29_;
        w5_ = w5_ - w22_;
        w22_ = w24_ * w36_;
        w5_ = w5_ - w22_;
        w22_ = w26_ * w33_;
        w5_ = w5_ + w22_;
        Pn_[10] = w5_;
        w5_ = ekf->P[11];
        w23_ = w23_ * w34_;
        w5_ = w5_ - w23_;
        w25_ = w25_ * w1_;
        w5_ = w5_ - w25_;
        w21_ = w21_ * w35_;
        w5_ = w5_ + w21_;
        w15_ = w15_ * w6_;
        w5_ = w5_ - w15_;
        w24_ = w24_ * w7_;
        w5_ = w5_ - w24_;
        w26_ = w26_ * w4_;
        w5_ = w5_ + w26_;
        Pn_[11] = w5_;
        w5_ = ekf->P[12];
        w27_ = w30_ * w27_;
        w5_ = w5_ - w27_;
        w27_ = w32_ * w30_;
        w5_ = w5_ - w27_;
        w27_ = w28_ * w28_;
        w5_ = w5_ + w27_;
        w29_ = w36_ * w29_;
        w5_ = w5_ - w29_;
        w29_ = w36_ * w16_;
        w31_ = w31_ - w29_;
        w29_ = w31_ * w36_;
        w5_ = w5_ - w29_;
        w29_ = w33_ * w33_;
        w5_ = w5_ + w29_;
        Pn_[12] = w5_;
        w5_ = ekf->P[13];
        w30_ = w30_ * w34_;
        w5_ = w5_ - w30_;
        w32_ = w32_ * w1_;
        w5_ = w5_ - w32_;
        w28_ = w28_ * w35_;
        w5_ = w5_ + w28_;
        w36_ = w36_ * w6_;
        w5_ = w5_ - w36_;
        w31_ = w31_ * w7_;
        w5_ = w5_ - w31_;
        w33_ = w33_ * w4_;
        w5_ = w5_ + w33_;
        Pn_[13] = w5_;
        w5_ = ekf->P[14];
        w34_ = w1_ * w34_;
        w5_ = w5_ - w34_;
        w2_ = w2_ * w1_;
        w5_ = w5_ - w2_;
        w35_ = w35_ * w35_;
        w5_ = w5_ + w35_;
        w6_ = w7_ * w6_;
        w5_ = w5_ - w6_;
        w16_ = w7_ * w16_;
        w9_ = w9_ - w16_;
        w9_ = w9_ * w7_;
        w5_ = w5_ - w9_;
        w4_ = w4_ * w4_;
        w5_ = w5_ + w4_;
        Pn_[14] = w5_;
        ekf->x[0] = xn_[0];
        ekf->x[1] = xn_[1];
        ekf->x[2] = xn_[2];
        ekf->x[3] = xn_[3];
        ekf->x[4] = xn_[4];
        ekf->P[0] = Pn_[0];
        ekf->P[1] = Pn_[1];
        ekf->P[2] = Pn_[2];
        ekf->P[3] = Pn_[3];
        ekf->P[4] = Pn_[4];
        ekf->P[5] = Pn_[5];
        ekf->P[6] = Pn_[6];
        ekf->P[7] = Pn_[7];
        ekf->P[8] = Pn_[8];
        ekf->P[9] = Pn_[9];
        ekf->P[10] = Pn_[10];
        ekf->P[11] = Pn_[11];
        ekf->P[12] = Pn_[12];
        ekf->P[13] = Pn_[13];
        ekf->P[14] = Pn_[14];
    }
    return ekf->x[4];
}

/* Propagate to k+1 with the input held over the sample (RK4 and F P F' + Qd).
 * A new state out of its bounds, a variance not in (0, bound^2] or a
 * covariance beyond twice the geometric mean of its variances (or any NaN)
 * restarts the filter (arm_sea_ekf_init) with ARM_SEA_STATUS_STATE. */
ARM_SEA_INLINE void arm_sea_ekf_predict(arm_sea_ekf_t *ekf, arm_sea_real tau_m)
{
    if (!ARM_SEA_FINITE(tau_m)) {
        ekf->status |= ARM_SEA_STATUS_INPUT;
        tau_m = ARM_SEA_LIT(0.0, 0.0);  /* the holding input */
    }
    {
        arm_sea_real w0_;
        arm_sea_real w1_;
        arm_sea_real w2_;
        arm_sea_real w3_;
        arm_sea_real w4_;
        arm_sea_real w5_;
        arm_sea_real w6_;
        arm_sea_real w7_;
        arm_sea_real w8_;
        arm_sea_real w9_;
        arm_sea_real w10_;
        arm_sea_real w11_;
        arm_sea_real w12_;
        arm_sea_real w13_;
        arm_sea_real w14_;
        arm_sea_real w15_;
        arm_sea_real w16_;
        arm_sea_real w17_;
        arm_sea_real w18_;
        arm_sea_real w19_;
        arm_sea_real w20_;
        arm_sea_real w21_;
        arm_sea_real w22_;
        arm_sea_real w23_;
        arm_sea_real w24_;
        arm_sea_real w25_;
        arm_sea_real w26_;
        arm_sea_real w27_;
        arm_sea_real w28_;
        arm_sea_real w29_;
        arm_sea_real w30_;
        arm_sea_real w31_;
        arm_sea_real w32_;
        arm_sea_real w33_;
        arm_sea_real w34_;
        arm_sea_real w35_;
        arm_sea_real w36_;
        arm_sea_real w37_;
        arm_sea_real w38_;
        arm_sea_real w39_;
        arm_sea_real w40_;
        arm_sea_real w41_;
        arm_sea_real w42_;
        arm_sea_real w43_;
        arm_sea_real w44_;
        arm_sea_real w45_;
        arm_sea_real w46_;
        arm_sea_real w47_;
        arm_sea_real w48_;
        arm_sea_real w49_;
        arm_sea_real w50_;
        arm_sea_real w51_;
        arm_sea_real w52_;
        arm_sea_real w53_;
        arm_sea_real w54_;
        arm_sea_real w55_;
        arm_sea_real w56_;
        arm_sea_real w57_;
        arm_sea_real w58_;
        arm_sea_real w59_;
        arm_sea_real w60_;
        arm_sea_real w61_;
        arm_sea_real w62_;
        arm_sea_real w63_;
        arm_sea_real w64_;
        arm_sea_real w65_;
        arm_sea_real w66_;
        arm_sea_real w67_;
        arm_sea_real w68_;
        arm_sea_real w69_;
        arm_sea_real xn_[5];
        arm_sea_real Pn_[15];
        w0_ = ekf->x[0];
        w1_ = ARM_SEA_LIT(0.00016666666666666666, 1.6666666e-04);
        w2_ = ekf->x[2];
        w3_ = ARM_SEA_LIT(0.0005, 5.0e-04);
        w4_ = tau_m;
        w5_ = ARM_SEA_LIT(1e-05, 1.0e-05);
        w6_ = w5_ * w2_;
        w6_ = w4_ - w6_;
        w7_ = ARM_SEA_LIT(0.02, 2.0e-02);
        w8_ = ARM_SEA_LIT(2.0, 2.0);
        w9_ = w2_ / w8_;
        w9_ = ARM_SEA_TANH_(w9_);
        w10_ = w7_ * w9_;
        w6_ = w6_ - w10_;
        w10_ = ARM_SEA_LIT(300.0, 3.0e+02);
        w11_ = ekf->x[1];
        w12_ = w10_ * w11_;
        w13_ = ARM_SEA_LIT(50.0, 5.0e+01);
        w12_ = w12_ / w13_;
        w6_ = w6_ + w12_;
        w12_ = w10_ * w0_;
        w14_ = ARM_SEA_LIT(2500.0, 2.5e+03);
        w12_ = w12_ / w14_;
        w6_ = w6_ - w12_;
        w12_ = ARM_SEA_LIT(3e-05, 3.0e-05);
        w6_ = w6_ / w12_;
        w15_ = w3_ * w6_;
        w15_ = w2_ + w15_;
        w16_ = w15_ + w15_;
        w16_ = w2_ + w16_;
        w17_ = w5_ * w15_;
        w17_ = w4_ - w17_;
        w18_ = w15_ / w8_;
        w18_ = ARM_SEA_TANH_(w18_);
        w19_ = w7_ * w18_;
        w17_ = w17_ - w19_;
        w19_ = ekf->x[3];
        w20_ = w3_ * w19_;
        w20_ = w11_ + w20_;
        w21_ = w10_ * w20_;
        w21_ = w21_ / w13_;
        w17_ = w17_ + w21_;
        w21_ = w3_ * w2_;
        w21_ = w0_ + w21_;
        w22_ = w10_ * w21_;
        w22_ = w22_ / w14_;
        w17_ = w17_ - w22_;
        w17_ = w17_ / w12_;
        w22_ = w3_ * w17_;
        w22_ = w2_ + w22_;
        w23_ = w22_ + w22_;
        w16_ = w16_ + w23_;
        w23_ = ARM_SEA_LIT(0.001, 1.0e-03);
        w24_ = w5_ * w22_;
        w24_ = w4_ - w24_;
        w25_ = w22_ / w8_;
        w25_ = ARM_SEA_TANH_(w25_);
        w26_ = w7_ * w25_;
        w24_ = w24_ - w26_;
        w26_ = ekf->x[4];
        w27_ = w10_ * w11_;
        w27_ = w26_ - w27_;
        w28_ = ARM_SEA_LIT(0.05, 5.0e-02);
        w29_ = w28_ * w19_;
        w27_ = w27_ - w29_;
        w29_ = w10_ * w0_;
        w29_ = w29_ / w13_;
        w27_ = w27_ + w29_;
        w29_ = ARM_SEA_LIT(5.886, 5.886);
        w30_ = ARM_SEA_SIN_(w11_);
        w30_ = w29_ * w30_;
        w27_ = w27_ - w30_;
        w30_ = ARM_SEA_LIT(0.19999999999999998, 2.0e-01);
        w27_ = w27_ / w30_;
        w31_ = w3_ * w27_;
        w31_ = w19_ + w31_;
        w32_ = w3_ * w31_;
        w32_ = w11_ + w32_;
        w33_ = w10_ * w32_;
        w33_ = w33_ / w13_;
        w24_ = w24_ + w33_;
        w15_ = w3_ * w15_;
        w15_ = w0_ + w15_;
        w33_ = w10_ * w15_;
        w33_ = w33_ / w14_;
        w24_ = w24_ - w33_;
        w24_ = w24_ / w12_;
        w33_ = w23_ * w24_;
        w33_ = w2_ + w33_;
        w16_ = w16_ + w33_;
        w16_ = w1_ * w16_;
        w16_ = w0_ + w16_;
        xn_[0] = w16_;
        w16_ = w31_ + w31_;
        w16_ = w19_ + w16_;
        w34_ = w10_ * w20_;
        w34_ = w26_ - w34_;
        w31_ = w28_ * w31_;
        w34_ = w34_ - w31_;
        w21_ = w10_ * w21_;
        w21_ = w21_ / w13_;
        w34_ = w34_ + w21_;
        w21_ = ARM_SEA_SIN_(w20_);
        w21_ = w29_ * w21_;
        w34_ = w34_ - w21_;
        w34_ = w34_ / w30_;
        w3_ = w3_ * w34_;
        w3_ = w19_ + w3_;
        w21_ = w3_ + w3_;
        w16_ = w16_ + w21_;
        w21_ = w10_ * w32_;
        w21_ = w26_ - w21_;
        w31_ = w28_ * w3_;
        w21_ = w21_ - w31_;
        w15_ = w10_ * w15_;
        w15_ = w15_ / w13_;
        w21_ = w21_ + w15_;
        w15_ = ARM_SEA_SIN_(w32_);
        w15_ = w29_ * w15_;
        w21_ = w21_ - w15_;
        w21_ = w21_ / w30_;
        w15_ = w23_ * w21_;
        w15_ = w19_ + w15_;
        w16_ = w16_ + w15_;
        w16_ = w1_ * w16_;
        w16_ = w11_ + w16_;
        xn_[1] = w16_;
        w17_ = w17_ + w17_;
        w6_ = w6_ + w17_;
        w24_ = w24_ + w24_;
        w6_ = w6_ + w24_;
        w24_ = w5_ * w33_;
        w4_ = w4_ - w24_;
        w33_ = w33_ / w8_;
        w33_ = ARM_SEA_TANH_(w33_);
        w8_ = w7_ * w33_;
        w4_ = w4_ - w8_;
        w3_ = w23_ * w3_;
        w3_ = w11_ + w3_;
        w8_ = w10_ * w3_;
        w8_ = w8_ / w13_;
        w4_ = w4_ + w8_;
        w22_ = w23_ * w22_;
        w0_ = w0_ + w22_;
        w22_ = w10_ * w0_;
        w22_ = w22_ / w14_;
        w4_ = w4_ - w22_;
        w4_ = w4_ / w12_;
        w6_ = w6_ + w4_;
        w6_ = w1_ * w6_;
        w2_ = w2_ + w6_;
        xn_[2] = w2_;
        w34_ = w34_ + w34_;
        w27_ = w27_ + w34_;
        w21_ = w21_ + w21_;
        w27_ = w27_ + w21_;
        w21_ = w10_ * w3_;
        w21_ = w26_ - w21_;
        w15_ = w28_ * w15_;
        w21_ = w21_ - w15_;
        w0_ = w10_ * w0_;
        w0_ = w0_ / w13_;
        w21_ = w21_ + w0_;
        w0_ = ARM_SEA_SIN_(w3_);
        w0_ = w29_ * w0_;
        w21_ = w21_ - w0_;
        w21_ = w21_ / w30_;
        w27_ = w27_ + w21_;
        w27_ = w1_ * w27_;
        w19_ = w19_ + w27_;
        xn_[3] = w19_;
        xn_[4] = w26_;
        w26_ = ARM_SEA_LIT(1.0, 1.0);
        w19_ = ARM_SEA_LIT(-4.000000000000001, -4.0);
        w27_ = ARM_SEA_LIT(33.333333333333336, 3.3333332e+01);
        w21_ = ARM_SEA_LIT(2.0000000000000005e-05, 2.0e-05);
        w30_ = ARM_SEA_LIT(-0.020000000000000004, -2.0e-02);
        w18_ = w18_ * w18_;
        w18_ = w26_ - w18_;
        w30_ = w30_ * w18_;
        w21_ = w21_ - w30_;
        w30_ = ARM_SEA_LIT(-0.12000000000000001, -1.2e-01);
        w21_ = w21_ + w30_;
        w30_ = w27_ * w21_;
        w19_ = w19_ + w30_;
        w30_ = ARM_SEA_LIT(4.5e-05, 4.5e-05);
        w0_ = ARM_SEA_LIT(0.0001666666666666667, 1.6666666e-04);
        w13_ = w0_ * w21_;
        w25_ = w25_ * w25_;
        w25_ = w26_ - w25_;
        w15_ = ARM_SEA_LIT(8.333333333333334, 8.333333);
        w34_ = w15_ * w21_;
        w34_ = w25_ * w34_;
        w34_ = w7_ * w34_;
        w13_ = w13_ + w34_;
        w30_ = w30_ - w13_;
        w13_ = ARM_SEA_LIT(-0.11988, -1.1988e-01);
        w30_ = w30_ + w13_;
        w13_ = w27_ * w30_;
        w19_ = w19_ + w13_;
        w19_ = w1_ * w19_;
        w19_ = w26_ + w19_;
        w13_ = ekf->P[0];
        w34_ = w19_ * w13_;
        w2_ = ARM_SEA_LIT(200.0, 2.0e+02);
        w6_ = ARM_SEA_LIT(-0.001, -1.0e-03);
        w6_ = w6_ - w18_;
        w4_ = ARM_SEA_LIT(6.0, 6.0);
        w6_ = w6_ + w4_;
        w12_ = w27_ * w6_;
        w2_ = w2_ + w12_;
        w12_ = ARM_SEA_LIT(1.25e-06, 1.25e-06);
        w22_ = ARM_SEA_LIT(-300.0, -3.0e+02);
        w11_ = ARM_SEA_COS_(w11_);
        w11_ = w29_ * w11_;
        w11_ = w22_ - w11_;
        w12_ = w12_ * w11_;
        w12_ = w26_ + w12_;
        w14_ = w4_ * w12_;
        w0_ = w0_ * w6_;
        w15_ = w15_ * w6_;
        w15_ = w25_ * w15_;
        w15_ = w7_ * w15_;
        w0_ = w0_ + w15_;
        w14_ = w14_ - w0_;
        w0_ = ARM_SEA_LIT(-0.006, -6.0e-03);
        w14_ = w14_ + w0_;
        w0_ = w27_ * w14_;
        w2_ = w2_ + w0_;
        w2_ = w1_ * w2_;
        w0_ = ekf->P[1];
        w15_ = w2_ * w0_;
        w34_ = w34_ + w15_;
        w15_ = ARM_SEA_LIT(16.666666666666668, 1.6666666e+01);
        w8_ = ARM_SEA_LIT(-1e-05, -1.0e-05);
        w24_ = ARM_SEA_LIT(0.01, 1.0e-02);
        w9_ = w9_ * w9_;
        w9_ = w26_ - w9_;
        w24_ = w24_ * w9_;
        w8_ = w8_ - w24_;
        w24_ = w15_ * w8_;
        w24_ = w26_ + w24_;
        w9_ = w24_ + w24_;
        w9_ = w26_ + w9_;
        w17_ = ARM_SEA_LIT(-6e-05, -6.0e-05);
        w16_ = w5_ * w24_;
        w31_ = ARM_SEA_LIT(0.5, 5.0e-01);
        w35_ = w31_ * w24_;
        w18_ = w18_ * w35_;
        w18_ = w7_ * w18_;
        w16_ = w16_ + w18_;
        w17_ = w17_ - w16_;
        w16_ = w15_ * w17_;
        w16_ = w26_ + w16_;
        w18_ = w16_ + w16_;
        w9_ = w9_ + w18_;
        w18_ = w5_ * w16_;
        w35_ = w31_ * w16_;
        w35_ = w25_ * w35_;
        w35_ = w7_ * w35_;
        w18_ = w18_ + w35_;
        w35_ = ARM_SEA_LIT(6e-05, 6.0e-05);
        w35_ = w35_ * w24_;
        w18_ = w18_ + w35_;
        w35_ = w27_ * w18_;
        w35_ = w26_ - w35_;
        w9_ = w9_ + w35_;
        w9_ = w1_ * w9_;
        w36_ = ekf->P[2];
        w37_ = w9_ * w36_;
        w34_ = w34_ + w37_;
        w37_ = ARM_SEA_LIT(0.10000000000000002, 1.0e-01);
        w38_ = ARM_SEA_LIT(-5.000000000000002e-07, -5.0e-07);
        w39_ = ARM_SEA_LIT(0.0005000000000000001, 5.0e-04);
        w39_ = w39_ * w25_;
        w38_ = w38_ - w39_;
        w39_ = ARM_SEA_LIT(0.0029996249999999997, 2.999625e-03);
        w38_ = w38_ + w39_;
        w27_ = w27_ * w38_;
        w27_ = w37_ + w27_;
        w27_ = w1_ * w27_;
        w39_ = ekf->P[3];
        w25_ = w27_ * w39_;
        w34_ = w34_ + w25_;
        w25_ = ARM_SEA_LIT(4.166666666666667e-08, 4.1666667e-08);
        w40_ = ekf->P[4];
        w41_ = w25_ * w40_;
        w34_ = w34_ + w41_;
        w41_ = w34_ * w19_;
        w42_ = w19_ * w0_;
        w43_ = ekf->P[5];
        w44_ = w2_ * w43_;
        w42_ = w42_ + w44_;
        w44_ = ekf->P[6];
        w45_ = w9_ * w44_;
        w42_ = w42_ + w45_;
        w45_ = ekf->P[7];
        w46_ = w27_ * w45_;
        w42_ = w42_ + w46_;
        w46_ = ekf->P[8];
        w47_ = w25_ * w46_;
        w42_ = w42_ + w47_;
        w47_ = w42_ * w2_;
        w41_ = w41_ + w47_;
        w47_ = w19_ * w36_;
        w48_ = w2_ * w44_;
        w47_ = w47_ + w48_;
        w48_ = ekf->P[9];
        w49_ = w9_ * w48_;
        w47_ = w47_ + w49_;
        w49_ = ekf->P[10];
        w50_ = w27_ * w49_;
        w47_ = w47_ + w50_;
        w50_ = ekf->P[11];
        w51_ = w25_ * w50_;
        w47_ = w47_ + w51_;
        w51_ = w47_ * w9_;
        w41_ = w41_ + w51_;
        w51_ = w19_ * w39_;
        w52_ = w2_ * w45_;
        w51_ = w51_ + w52_;
        w52_ = w9_ * w49_;
        w51_ = w51_ + w52_;
        w52_ = ekf->P[12];
        w53_ = w27_ * w52_;
        w51_ = w51_ + w53_;
        w53_ = ekf->P[13];
        w54_ = w25_ * w53_;
        w51_ = w51_ + w54_;
        w54_ = w51_ * w27_;
        w41_ = w41_ + w54_;
        w19_ = w19_ * w40_;
        w2_ = w2_ * w46_;
        w19_ = w19_ + w2_;
        w9_ = w9_ * w50_;
        w19_ = w19_ + w9_;
        w27_ = w27_ * w53_;
        w19_ = w19_ + w27_;
        w27_ = ekf->P[14];
        w9_ = w25_ * w27_;
        w19_ = w19_ + w9_;
        w25_ = w25_ * w19_;
        w41_ = w41_ + w25_;
        w25_ = ARM_SEA_LIT(2.9032783482334166e-09, 2.9032783e-09);
        w41_ = w41_ + w25_;
        Pn_[0] = w41_;
        w41_ = ARM_SEA_LIT(0.05999625, 5.999625e-02);
        w25_ = ARM_SEA_LIT(0.005, 5.0e-03);
        w9_ = ARM_SEA_LIT(5.991000093749999, 5.991);
        w2_ = ARM_SEA_LIT(4.4145000000000005e-05, 4.4145e-05);
        w32_ = ARM_SEA_COS_(w32_);
        w2_ = w2_ * w32_;
        w9_ = w9_ - w2_;
        w2_ = w25_ * w9_;
        w41_ = w41_ + w2_;
        w41_ = w1_ * w41_;
        w2_ = w34_ * w41_;
        w54_ = w25_ * w11_;
        w55_ = ARM_SEA_LIT(0.000125, 1.25e-04);
        w56_ = w55_ * w11_;
        w22_ = w22_ - w56_;
        w20_ = ARM_SEA_COS_(w20_);
        w56_ = w29_ * w20_;
        w22_ = w22_ - w56_;
        w56_ = w25_ * w22_;
        w54_ = w54_ + w56_;
        w56_ = ARM_SEA_LIT(0.3, 3.0e-01);
        w57_ = w10_ * w12_;
        w55_ = w55_ * w22_;
        w57_ = w57_ + w55_;
        w57_ = w56_ - w57_;
        w12_ = w32_ * w12_;
        w12_ = w29_ * w12_;
        w57_ = w57_ - w12_;
        w12_ = w25_ * w57_;
        w54_ = w54_ + w12_;
        w54_ = w1_ * w54_;
        w54_ = w26_ + w54_;
        w12_ = w42_ * w54_;
        w2_ = w2_ + w12_;
        w12_ = ARM_SEA_LIT(1.5e-05, 1.5e-05);
        w55_ = ARM_SEA_LIT(-3.75e-07, -3.75e-07);
        w58_ = ARM_SEA_LIT(0.003, 3.0e-03);
        w58_ = w58_ * w24_;
        w55_ = w55_ + w58_;
        w58_ = w25_ * w55_;
        w12_ = w12_ + w58_;
        w12_ = w1_ * w12_;
        w58_ = w47_ * w12_;
        w2_ = w2_ + w58_;
        w58_ = ARM_SEA_LIT(2.9997499999999997, 2.99975);
        w24_ = ARM_SEA_LIT(0.0025, 2.5e-03);
        w59_ = ARM_SEA_LIT(-0.19999375, -1.9999374e-01);
        w60_ = ARM_SEA_LIT(0.0029430000000000003, 2.943e-03);
        w60_ = w60_ * w20_;
        w59_ = w59_ - w60_;
        w24_ = w24_ * w59_;
        w24_ = w26_ + w24_;
        w60_ = w24_ + w24_;
        w58_ = w58_ + w60_;
        w60_ = ARM_SEA_LIT(-0.14998124999999998, -1.4998125e-01);
        w20_ = w28_ * w24_;
        w60_ = w60_ - w20_;
        w20_ = ARM_SEA_LIT(0.0029426321249999996, 2.9426322e-03);
        w20_ = w20_ * w32_;
        w60_ = w60_ - w20_;
        w20_ = w25_ * w60_;
        w20_ = w26_ + w20_;
        w58_ = w58_ + w20_;
        w58_ = w1_ * w58_;
        w61_ = w51_ * w58_;
        w2_ = w2_ + w61_;
        w61_ = ARM_SEA_LIT(0.009999375, 9.999375e-03);
        w62_ = ARM_SEA_LIT(0.999500015625, 9.9950004e-01);
        w63_ = ARM_SEA_LIT(7.357500000000001e-06, 7.3575e-06);
        w63_ = w63_ * w32_;
        w62_ = w62_ - w63_;
        w63_ = w25_ * w62_;
        w61_ = w61_ + w63_;
        w61_ = w1_ * w61_;
        w63_ = w19_ * w61_;
        w2_ = w2_ + w63_;
        w63_ = ARM_SEA_LIT(9.131842715105761e-15, 9.131843e-15);
        w2_ = w2_ + w63_;
        Pn_[1] = w2_;
        w2_ = ARM_SEA_LIT(-4000.0000000000005, -4.0e+03);
        w63_ = ARM_SEA_LIT(66666.66666666667, 6.6666664e+04);
        w32_ = w63_ * w21_;
        w2_ = w2_ + w32_;
        w32_ = w63_ * w30_;
        w2_ = w2_ + w32_;
        w32_ = ARM_SEA_LIT(33333.333333333336, 3.3333332e+04);
        w64_ = ARM_SEA_LIT(8.998875000000002e-05, 8.998875e-05);
        w65_ = ARM_SEA_LIT(0.0003333333333333334, 3.3333333e-04);
        w66_ = w65_ * w30_;
        w33_ = w33_ * w33_;
        w33_ = w26_ - w33_;
        w30_ = w15_ * w30_;
        w30_ = w33_ * w30_;
        w30_ = w7_ * w30_;
        w66_ = w66_ + w30_;
        w64_ = w64_ - w66_;
        w66_ = ARM_SEA_LIT(0.12000000000000001, 1.2e-01);
        w30_ = ARM_SEA_LIT(0.01666666666666667, 1.6666668e-02);
        w30_ = w30_ * w21_;
        w30_ = w26_ + w30_;
        w66_ = w66_ * w30_;
        w64_ = w64_ - w66_;
        w64_ = w32_ * w64_;
        w2_ = w2_ + w64_;
        w2_ = w1_ * w2_;
        w64_ = w34_ * w2_;
        w66_ = ARM_SEA_LIT(200000.0, 2.0e+05);
        w21_ = w63_ * w6_;
        w66_ = w66_ + w21_;
        w21_ = w63_ * w14_;
        w66_ = w66_ + w21_;
        w21_ = ARM_SEA_LIT(2.5e-06, 2.5e-06);
        w67_ = w21_ * w22_;
        w67_ = w26_ + w67_;
        w68_ = w4_ * w67_;
        w69_ = w65_ * w14_;
        w14_ = w15_ * w14_;
        w14_ = w33_ * w14_;
        w14_ = w7_ * w14_;
        w69_ = w69_ + w14_;
        w68_ = w68_ - w69_;
        w69_ = ARM_SEA_LIT(0.0020000000000000005, 2.0e-03);
        w69_ = w69_ * w6_;
        w68_ = w68_ - w69_;
        w68_ = w32_ * w68_;
        w66_ = w66_ + w68_;
        w66_ = w1_ * w66_;
        w68_ = w42_ * w66_;
        w64_ = w64_ + w68_;
        w8_ = w32_ * w8_;
        w17_ = w63_ * w17_;
        w8_ = w8_ + w17_;
        w18_ = w32_ * w18_;
        w18_ = -w18_;
        w18_ = w18_ + w18_;
        w8_ = w8_ + w18_;
        w18_ = ARM_SEA_LIT(4.500000000000001e-08, 4.5e-08);
        w5_ = w5_ * w35_;
        w35_ = w31_ * w35_;
        w35_ = w33_ * w35_;
        w35_ = w7_ * w35_;
        w5_ = w5_ + w35_;
        w18_ = w18_ - w5_;
        w5_ = ARM_SEA_LIT(0.00012, 1.2e-04);
        w5_ = w5_ * w16_;
        w18_ = w18_ - w5_;
        w18_ = w32_ * w18_;
        w8_ = w8_ + w18_;
        w8_ = w1_ * w8_;
        w8_ = w26_ + w8_;
        w18_ = w47_ * w8_;
        w64_ = w64_ + w18_;
        w18_ = ARM_SEA_LIT(200.00000000000003, 2.0e+02);
        w63_ = w63_ * w38_;
        w18_ = w18_ + w63_;
        w63_ = ARM_SEA_LIT(0.006, 6.0e-03);
        w5_ = w63_ * w24_;
        w65_ = w65_ * w38_;
        w15_ = w15_ * w38_;
        w15_ = w33_ * w15_;
        w7_ = w7_ * w15_;
        w65_ = w65_ + w7_;
        w5_ = w5_ - w65_;
        w65_ = ARM_SEA_LIT(-6.000000000000002e-06, -6.0e-06);
        w5_ = w5_ + w65_;
        w5_ = w32_ * w5_;
        w18_ = w18_ + w5_;
        w18_ = w1_ * w18_;
        w5_ = w51_ * w18_;
        w64_ = w64_ + w5_;
        w5_ = ARM_SEA_LIT(-2.5e-09, -2.5e-09);
        w21_ = w21_ * w33_;
        w5_ = w5_ - w21_;
        w21_ = ARM_SEA_LIT(1.4998125000000001e-05, 1.4998125e-05);
        w5_ = w5_ + w21_;
        w32_ = w32_ * w5_;
        w31_ = w31_ + w32_;
        w31_ = w1_ * w31_;
        w32_ = w19_ * w31_;
        w64_ = w64_ + w32_;
        w32_ = ARM_SEA_LIT(4.011118056880809e-06, 4.011118e-06);
        w64_ = w64_ + w32_;
        Pn_[2] = w64_;
        w64_ = ARM_SEA_LIT(89.9925, 8.99925e+01);
        w32_ = ARM_SEA_LIT(10.0, 1.0e+01);
        w5_ = w32_ * w9_;
        w64_ = w64_ + w5_;
        w5_ = ARM_SEA_LIT(5.0, 5.0);
        w21_ = ARM_SEA_LIT(-0.004499437500000001, -4.4994373e-03);
        w33_ = ARM_SEA_LIT(0.00025, 2.5e-04);
        w9_ = w33_ * w9_;
        w21_ = w21_ - w9_;
        w4_ = w4_ * w30_;
        w21_ = w21_ + w4_;
        w4_ = ARM_SEA_LIT(8.827896375000001e-05, 8.827896e-05);
        w3_ = ARM_SEA_COS_(w3_);
        w4_ = w4_ * w3_;
        w21_ = w21_ - w4_;
        w21_ = w5_ * w21_;
        w64_ = w64_ + w21_;
        w64_ = w1_ * w64_;
        w34_ = w34_ * w64_;
        w11_ = w5_ * w11_;
        w22_ = w32_ * w22_;
        w11_ = w11_ + w22_;
        w22_ = w32_ * w57_;
        w11_ = w11_ + w22_;
        w37_ = w37_ * w6_;
        w10_ = w10_ * w67_;
        w57_ = w33_ * w57_;
        w10_ = w10_ + w57_;
        w37_ = w37_ - w10_;
        w67_ = w3_ * w67_;
        w67_ = w29_ * w67_;
        w37_ = w37_ - w67_;
        w37_ = w5_ * w37_;
        w11_ = w11_ + w37_;
        w11_ = w1_ * w11_;
        w42_ = w42_ * w11_;
        w34_ = w34_ + w42_;
        w42_ = ARM_SEA_LIT(0.03, 3.0e-02);
        w37_ = w32_ * w55_;
        w42_ = w42_ + w37_;
        w37_ = ARM_SEA_LIT(-2.2500000000000005e-06, -2.25e-06);
        w55_ = w33_ * w55_;
        w37_ = w37_ - w55_;
        w63_ = w63_ * w16_;
        w37_ = w37_ + w63_;
        w63_ = ARM_SEA_LIT(4.414500000000001e-08, 4.4145e-08);
        w63_ = w63_ * w3_;
        w37_ = w37_ - w63_;
        w37_ = w5_ * w37_;
        w42_ = w42_ + w37_;
        w42_ = w1_ * w42_;
        w47_ = w47_ * w42_;
        w34_ = w34_ + w47_;
        w47_ = ARM_SEA_LIT(-0.25, -2.5e-01);
        w59_ = w32_ * w59_;
        w47_ = w47_ + w59_;
        w60_ = w32_ * w60_;
        w47_ = w47_ + w60_;
        w60_ = ARM_SEA_LIT(0.0003000000000000001, 3.0e-04);
        w56_ = w56_ * w24_;
        w28_ = w28_ * w20_;
        w56_ = w56_ + w28_;
        w60_ = w60_ - w56_;
        w23_ = w23_ * w24_;
        w23_ = w3_ * w23_;
        w29_ = w29_ * w23_;
        w60_ = w60_ - w29_;
        w60_ = w5_ * w60_;
        w47_ = w47_ + w60_;
        w47_ = w1_ * w47_;
        w26_ = w26_ + w47_;
        w51_ = w51_ * w26_;
        w34_ = w34_ + w51_;
        w51_ = ARM_SEA_LIT(14.99875, 1.499875e+01);
        w32_ = w32_ * w62_;
        w51_ = w51_ + w32_;
        w32_ = ARM_SEA_LIT(0.99925009375, 9.992501e-01);
        w33_ = w33_ * w62_;
        w32_ = w32_ - w33_;
        w33_ = ARM_SEA_LIT(1.4713160625e-05, 1.471316e-05);
        w33_ = w33_ * w3_;
        w32_ = w32_ - w33_;
        w5_ = w5_ * w32_;
        w51_ = w51_ + w5_;
        w1_ = w1_ * w51_;
        w51_ = w19_ * w1_;
        w34_ = w34_ + w51_;
        w51_ = ARM_SEA_LIT(3.369749733600606e-11, 3.3697496e-11);
        w34_ = w34_ + w51_;
        Pn_[3] = w34_;
        w34_ = ARM_SEA_LIT(3.944877829771925e-11, 3.9448778e-11);
        w19_ = w19_ + w34_;
        Pn_[4] = w19_;
        w19_ = w41_ * w13_;
        w34_ = w54_ * w0_;
        w19_ = w19_ + w34_;
        w34_ = w12_ * w36_;
        w19_ = w19_ + w34_;
        w34_ = w58_ * w39_;
        w19_ = w19_ + w34_;
        w34_ = w61_ * w40_;
        w19_ = w19_ + w34_;
        w34_ = w19_ * w41_;
        w51_ = w41_ * w0_;
        w5_ = w54_ * w43_;
        w51_ = w51_ + w5_;
        w5_ = w12_ * w44_;
        w51_ = w51_ + w5_;
        w5_ = w58_ * w45_;
        w51_ = w51_ + w5_;
        w5_ = w61_ * w46_;
        w51_ = w51_ + w5_;
        w5_ = w51_ * w54_;
        w34_ = w34_ + w5_;
        w5_ = w41_ * w36_;
        w32_ = w54_ * w44_;
        w5_ = w5_ + w32_;
        w32_ = w12_ * w48_;
        w5_ = w5_ + w32_;
        w32_ = w58_ * w49_;
        w5_ = w5_ + w32_;
        w32_ = w61_ * w50_;
        w5_ = w5_ + w32_;
        w32_ = w5_ * w12_;
        w34_ = w34_ + w32_;
        w32_ = w41_ * w39_;
        w33_ = w54_ * w45_;
        w32_ = w32_ + w33_;
        w33_ = w12_ * w49_;
        w32_ = w32_ + w33_;
        w33_ = w58_ * w52_;
        w32_ = w32_ + w33_;
        w33_ = w61_ * w53_;
        w32_ = w32_ + w33_;
        w33_ = w32_ * w58_;
        w34_ = w34_ + w33_;
        w41_ = w41_ * w40_;
        w54_ = w54_ * w46_;
        w41_ = w41_ + w54_;
        w12_ = w12_ * w50_;
        w41_ = w41_ + w12_;
        w58_ = w58_ * w53_;
        w41_ = w41_ + w58_;
        w58_ = w61_ * w27_;
        w41_ = w41_ + w58_;
        w61_ = w41_ * w61_;
        w34_ = w34_ + w61_;
        w61_ = ARM_SEA_LIT(6.2480288375513135e-15, 6.248029e-15);
        w34_ = w34_ + w61_;
        Pn_[5] = w34_;
        w34_ = w19_ * w2_;
        w61_ = w51_ * w66_;
        w34_ = w34_ + w61_;
        w61_ = w5_ * w8_;
        w34_ = w34_ + w61_;
        w61_ = w32_ * w18_;
        w34_ = w34_ + w61_;
        w61_ = w41_ * w31_;
        w34_ = w34_ + w61_;
        w61_ = ARM_SEA_LIT(1.029256016603221e-11, 1.029256e-11);
        w34_ = w34_ + w61_;
        Pn_[6] = w34_;
        w19_ = w19_ * w64_;
        w51_ = w51_ * w11_;
        w19_ = w19_ + w51_;
        w5_ = w5_ * w42_;
        w19_ = w19_ + w5_;
        w32_ = w32_ * w26_;
        w19_ = w19_ + w32_;
        w32_ = w41_ * w1_;
        w19_ = w19_ + w32_;
        w32_ = ARM_SEA_LIT(1.5618532848193032e-11, 1.5618533e-11);
        w19_ = w19_ + w32_;
        Pn_[7] = w19_;
        w19_ = ARM_SEA_LIT(4.1660876984836445e-09, 4.166088e-09);
        w41_ = w41_ + w19_;
        Pn_[8] = w41_;
        w41_ = w2_ * w13_;
        w19_ = w66_ * w0_;
        w41_ = w41_ + w19_;
        w19_ = w8_ * w36_;
        w41_ = w41_ + w19_;
        w19_ = w18_ * w39_;
        w41_ = w41_ + w19_;
        w19_ = w31_ * w40_;
        w41_ = w41_ + w19_;
        w19_ = w41_ * w2_;
        w32_ = w2_ * w0_;
        w5_ = w66_ * w43_;
        w32_ = w32_ + w5_;
        w5_ = w8_ * w44_;
        w32_ = w32_ + w5_;
        w5_ = w18_ * w45_;
        w32_ = w32_ + w5_;
        w5_ = w31_ * w46_;
        w32_ = w32_ + w5_;
        w5_ = w32_ * w66_;
        w19_ = w19_ + w5_;
        w5_ = w2_ * w36_;
        w51_ = w66_ * w44_;
        w5_ = w5_ + w51_;
        w51_ = w8_ * w48_;
        w5_ = w5_ + w51_;
        w51_ = w18_ * w49_;
        w5_ = w5_ + w51_;
        w51_ = w31_ * w50_;
        w5_ = w5_ + w51_;
        w51_ = w5_ * w8_;
        w19_ = w19_ + w51_;
        w51_ = w2_ * w39_;
        w34_ = w66_ * w45_;
        w51_ = w51_ + w34_;
        w34_ = w8_ * w49_;
        w51_ = w51_ + w34_;
        w34_ = w18_ * w52_;
        w51_ = w51_ + w34_;
        w34_ = w31_ * w53_;
        w51_ = w51_ + w34_;
        w34_ = w51_ * w18_;
        w19_ = w19_ + w34_;
        w2_ = w2_ * w40_;
        w66_ = w66_ * w46_;
        w2_ = w2_ + w66_;
        w8_ = w8_ * w50_;
        w2_ = w2_ + w8_;
        w18_ = w18_ * w53_;
        w2_ = w2_ + w18_;
        w18_ = w31_ * w27_;
        w2_ = w2_ + w18_;
        w31_ = w2_ * w31_;
        w19_ = w19_ + w31_;
        w31_ = ARM_SEA_LIT(0.008097480386850079, 8.09748e-03);
        w19_ = w19_ + w31_;
        Pn_[9] = w19_;
        w41_ = w41_ * w64_;
        w32_ = w32_ * w11_;
        w41_ = w41_ + w32_;
        w5_ = w5_ * w42_;
        w41_ = w41_ + w5_;
        w51_ = w51_ * w26_;
        w41_ = w41_ + w51_;
        w51_ = w2_ * w1_;
        w41_ = w41_ + w51_;
        w51_ = ARM_SEA_LIT(4.0730459461781325e-08, 4.073046e-08);
        w41_ = w41_ + w51_;
        Pn_[10] = w41_;
        w41_ = ARM_SEA_LIT(1.9512305204614807e-07, 1.9512305e-07);
        w2_ = w2_ + w41_;
        Pn_[11] = w2_;
        w13_ = w64_ * w13_;
        w2_ = w11_ * w0_;
        w13_ = w13_ + w2_;
        w2_ = w42_ * w36_;
        w13_ = w13_ + w2_;
        w2_ = w26_ * w39_;
        w13_ = w13_ + w2_;
        w2_ = w1_ * w40_;
        w13_ = w13_ + w2_;
        w13_ = w13_ * w64_;
        w0_ = w64_ * w0_;
        w43_ = w11_ * w43_;
        w0_ = w0_ + w43_;
        w43_ = w42_ * w44_;
        w0_ = w0_ + w43_;
        w43_ = w26_ * w45_;
        w0_ = w0_ + w43_;
        w43_ = w1_ * w46_;
        w0_ = w0_ + w43_;
        w0_ = w0_ * w11_;
        w13_ = w13_ + w0_;
        w36_ = w64_ * w36_;
        w44_ = w11_ * w44_;
        w36_ = w36_ + w44_;
        w48_ = w42_ * w48_;
        w36_ = w36_ + w48_;
        w48_ = w26_ * w49_;
        w36_ = w36_ + w48_;
        w48_ = w1_ * w50_;
        w36_ = w36_ + w48_;
        w36_ = w36_ * w42_;
        w13_ = w13_ + w36_;
        w39_ = w64_ * w39_;
        w45_ = w11_ * w45_;
        w39_ = w39_ + w45_;
        w49_ = w42_ * w49_;
        w39_ = w39_ + w49_;
        w52_ = w26_ * w52_;
        w39_ = w39_ + w52_;
        w52_ = w1_ * w53_;
        w39_ = w39_ + w52_;
        w39_ = w39_ * w26_;
        w13_ = w13_ + w39_;
        w64_ = w64_ * w40_;
        w11_ = w11_ * w46_;
        w64_ = w64_ + w11_;
        w42_ = w42_ * w50_;
        w64_ = w64_ + w42_;
        w26_ = w26_ * w53_;
        w64_ = w64_ + w26_;
        w26_ = w1_ * w27_;
        w64_ = w64_ + w26_;
        w1_ = w64_ * w1_;
        w13_ = w13_ + w1_;
        w1_ = ARM_SEA_LIT(4.164653311416531e-08, 4.1646533e-08);
        w13_ = w13_ + w1_;
        Pn_[12] = w13_;
        w13_ = ARM_SEA_LIT(1.2497365681462715e-05, 1.2497366e-05);
        w64_ = w64_ + w13_;
        Pn_[13] = w64_;
        w27_ = w27_ + w25_;
        Pn_[14] = w27_;
        if (arm_sea_ekf_valid_(xn_, Pn_) == 0u) {
            const uint_least8_t status_ = ekf->status | ARM_SEA_STATUS_STATE;
            arm_sea_ekf_init(ekf);
            ekf->status = status_;
            return;
        }
        ekf->x[0] = xn_[0];
        ekf->x[1] = xn_[1];
        ekf->x[2] = xn_[2];
        ekf->x[3] = xn_[3];
        ekf->x[4] = xn_[4];
        ekf->P[0] = Pn_[0];
        ekf->P[1] = Pn_[1];
        ekf->P[2] = Pn_[2];
        ekf->P[3] = Pn_[3];
        ekf->P[4] = Pn_[4];
        ekf->P[5] = Pn_[5];
        ekf->P[6] = Pn_[6];
        ekf->P[7] = Pn_[7];
        ekf->P[8] = Pn_[8];
        ekf->P[9] = Pn_[9];
        ekf->P[10] = Pn_[10];
        ekf->P[11] = Pn_[11];
        ekf->P[12] = Pn_[12];
        ekf->P[13] = Pn_[13];
        ekf->P[14] = Pn_[14];
    }
}

/* Update with y[k], then predict with u[k]; returns the estimate at k (the
 * one at the start instead when only a corrupted state could give it). */
ARM_SEA_INLINE arm_sea_real arm_sea_ekf_step(arm_sea_ekf_t *ekf, arm_sea_real tau_m, arm_sea_real theta_m, arm_sea_real theta_l)
{
    const arm_sea_real estimate_ = arm_sea_ekf_update(ekf, theta_m, theta_l);
    arm_sea_ekf_predict(ekf, tau_m);
    if (!(estimate_ * estimate_ <= ARM_SEA_LIT(1.5472029984096738e+20, 1.547203e+20))) {
        return ekf->x[4];
    }
    return estimate_;
}

/* External force observer: one Q filter per measured signal. */
typedef struct {
    arm_sea_real xi[2][2];
    arm_sea_real estimate[1];
    uint_least8_t status;
} arm_sea_efo_t;

ARM_SEA_INLINE void arm_sea_efo_init(arm_sea_efo_t *efo)
{
    efo->xi[0][0] = ARM_SEA_LIT(0.0, 0.0);
    efo->xi[0][1] = ARM_SEA_LIT(0.0, 0.0);
    efo->xi[1][0] = ARM_SEA_LIT(0.0, 0.0);
    efo->xi[1][1] = ARM_SEA_LIT(0.0, 0.0);
    efo->estimate[0] = ARM_SEA_LIT(0.0, 0.0);
    efo->status = 0u;
}

/* Start at rest at the samples y: every Q filter at its constant signal, the
 * estimate the static one. Samples that are not finite or beyond their limits
 * start from zero, with the flag set. */
ARM_SEA_INLINE void arm_sea_efo_init_from(arm_sea_efo_t *efo, arm_sea_real theta_m, arm_sea_real theta_l)
{
    arm_sea_efo_init(efo);
    if (!(theta_m <= ARM_SEA_LIMIT_THETA_M && theta_m >= -ARM_SEA_LIMIT_THETA_M && theta_l <= ARM_SEA_LIMIT_THETA_L && theta_l >= -ARM_SEA_LIMIT_THETA_L)) {
        efo->status |= (ARM_SEA_FINITE(theta_m) && ARM_SEA_FINITE(theta_l)) ? ARM_SEA_STATUS_RANGE : ARM_SEA_STATUS_MEASUREMENT;  /* init cleared it */
        return;
    }
    efo->xi[0][0] = theta_m;
    efo->xi[1][0] = theta_l;
    efo->estimate[0] = -ARM_SEA_LIT(6.0, 6.0) * theta_m + ARM_SEA_LIT(305.88599999999997, 3.05886e+02) * theta_l;
}/* The EFO step's slow path, when its one test fails: every sample and state
 * tested on its own; rejected samples, or a restart at rest at the samples
 * when a state left its bounds (a false alarm costs only time). */
ARM_SEA_COLD_ arm_sea_real arm_sea_efo_step_fault_(arm_sea_efo_t *efo, arm_sea_real theta_m, arm_sea_real theta_l)
{
    if (!(theta_m <= ARM_SEA_LIMIT_THETA_M && theta_m >= -ARM_SEA_LIMIT_THETA_M && theta_l <= ARM_SEA_LIMIT_THETA_L && theta_l >= -ARM_SEA_LIMIT_THETA_L)) {
        efo->status |= (ARM_SEA_FINITE(theta_m) && ARM_SEA_FINITE(theta_l)) ? ARM_SEA_STATUS_RANGE : ARM_SEA_STATUS_MEASUREMENT;
        return efo->estimate[0];
    }
    {
        const arm_sea_real estimate0_ = (-ARM_SEA_LIT(0.0026557802153904394, 2.6557802e-03) * efo->xi[0][1] + (-ARM_SEA_LIT(0.02096920008171482, 2.09692e-02) * theta_m - ARM_SEA_LIT(5.979030799918285, 5.9790306) * efo->xi[0][0])) + (-ARM_SEA_LIT(45.71631394653424, 4.5716312e+01) * efo->xi[1][1] + (ARM_SEA_LIT(2797.3118616859565, 2.7973118e+03) * theta_l - ARM_SEA_LIT(2491.4258616859565, 2.4914258e+03) * efo->xi[1][0]));
        const arm_sea_real n0_0_ = ARM_SEA_LIT(0.0008852600717967971, 8.8526006e-04) * efo->xi[0][1] + (ARM_SEA_LIT(0.006989733360571523, 6.9897333e-03) * theta_m + ARM_SEA_LIT(0.9930102666394285, 9.930103e-01) * efo->xi[0][0]);
        const arm_sea_real n0_1_ = ARM_SEA_LIT(0.7705201435935757, 7.7052015e-01) * efo->xi[0][1] + (ARM_SEA_LIT(13.979466721142813, 1.3979466e+01) * theta_m - ARM_SEA_LIT(13.979466721142813, 1.3979466e+01) * efo->xi[0][0]);
        const arm_sea_real n1_0_ = ARM_SEA_LIT(0.0008852600717967971, 8.8526006e-04) * efo->xi[1][1] + (ARM_SEA_LIT(0.006989733360571523, 6.9897333e-03) * theta_l + ARM_SEA_LIT(0.9930102666394285, 9.930103e-01) * efo->xi[1][0]);
        const arm_sea_real n1_1_ = ARM_SEA_LIT(0.7705201435935757, 7.7052015e-01) * efo->xi[1][1] + (ARM_SEA_LIT(13.979466721142813, 1.3979466e+01) * theta_l - ARM_SEA_LIT(13.979466721142813, 1.3979466e+01) * efo->xi[1][0]);
        if (!(n0_0_ * n0_0_ <= ARM_SEA_LIT(43406979202187.266, 4.340698e+13) && n0_1_ * n0_1_ <= ARM_SEA_LIT(3.730114307212396e+17, 3.730114e+17) && n1_0_ * n1_0_ <= ARM_SEA_LIT(169558512508.544, 1.695585e+11) && n1_1_ * n1_1_ <= ARM_SEA_LIT(1457075901254842.2, 1.4570758e+15))) {
            const uint_least8_t status_ = efo->status | ARM_SEA_STATUS_STATE;
            arm_sea_efo_init_from(efo, theta_m, theta_l);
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

/* Returns the estimate of tau_ext at k from the samples y[k]. */
ARM_SEA_INLINE arm_sea_real arm_sea_efo_step(arm_sea_efo_t *efo, arm_sea_real theta_m, arm_sea_real theta_l)
{
    {
        const arm_sea_real estimate0_ = (-ARM_SEA_LIT(0.0026557802153904394, 2.6557802e-03) * efo->xi[0][1] + (-ARM_SEA_LIT(0.02096920008171482, 2.09692e-02) * theta_m - ARM_SEA_LIT(5.979030799918285, 5.9790306) * efo->xi[0][0])) + (-ARM_SEA_LIT(45.71631394653424, 4.5716312e+01) * efo->xi[1][1] + (ARM_SEA_LIT(2797.3118616859565, 2.7973118e+03) * theta_l - ARM_SEA_LIT(2491.4258616859565, 2.4914258e+03) * efo->xi[1][0]));
        const arm_sea_real n0_0_ = ARM_SEA_LIT(0.0008852600717967971, 8.8526006e-04) * efo->xi[0][1] + (ARM_SEA_LIT(0.006989733360571523, 6.9897333e-03) * theta_m + ARM_SEA_LIT(0.9930102666394285, 9.930103e-01) * efo->xi[0][0]);
        const arm_sea_real n0_1_ = ARM_SEA_LIT(0.7705201435935757, 7.7052015e-01) * efo->xi[0][1] + (ARM_SEA_LIT(13.979466721142813, 1.3979466e+01) * theta_m - ARM_SEA_LIT(13.979466721142813, 1.3979466e+01) * efo->xi[0][0]);
        const arm_sea_real n1_0_ = ARM_SEA_LIT(0.0008852600717967971, 8.8526006e-04) * efo->xi[1][1] + (ARM_SEA_LIT(0.006989733360571523, 6.9897333e-03) * theta_l + ARM_SEA_LIT(0.9930102666394285, 9.930103e-01) * efo->xi[1][0]);
        const arm_sea_real n1_1_ = ARM_SEA_LIT(0.7705201435935757, 7.7052015e-01) * efo->xi[1][1] + (ARM_SEA_LIT(13.979466721142813, 1.3979466e+01) * theta_l - ARM_SEA_LIT(13.979466721142813, 1.3979466e+01) * efo->xi[1][0]);
        /* one test on the fast path: every sample within its limit and every
         * new filter state within its bound; the slow path tests each on its own */
        const arm_sea_real test_ = theta_m * ARM_SEA_LIT(2.1828594099098418e+302, 4.1318984e+32) + theta_l * ARM_SEA_LIT(3.492575055855747e+303, 6.6110374e+33) + n0_0_ * ARM_SEA_LIT(2.728574262387317e+301, 5.164873e+31) + n0_1_ * ARM_SEA_LIT(2.9434352700650766e+299, 5.57158e+29) + n1_0_ * ARM_SEA_LIT(4.365718819819707e+302, 8.263797e+32) + n1_1_ * ARM_SEA_LIT(4.7094964321041225e+300, 8.914528e+30);
        if (!(ARM_SEA_FINITE(test_))) {
            return arm_sea_efo_step_fault_(efo, theta_m, theta_l);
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

#endif /* ARM_SEA_OBSERVER_H */
