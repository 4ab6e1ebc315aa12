/* fsea_observer.h: generated from templates/observer.h.j2 by rfsea-gen 0.1.0.
 * Do not edit: change the topology file and run `rfsea-gen generate fsea.toml`.
 *
 * Force-sensing SEA: grounded stator, spring between the screw nut and the load
 * Topology file fsea.toml, sha256 b93922aeaa9d8017396d2775abad017770c028cb0a57a303926e159f24513947
 * Model: linear, exact; sample time 0.001 s (1000.0 Hz).
 *
 * Observers of the external force:
 *   - a steady-state Kalman filter in filtered (current-estimate) form, on the
 *     augmented model discretised with a zero-order hold on the inputs
 *     (spectral radius of the error dynamics 0.7784207204664232);
 *   - a model-inverse external force observer (EFO) with a critically damped
 *     Q filter of order 2 at 25.0 Hz, discretised by Tustin.
 *
 * State x (SI units):
 *   x[0] theta_m [rad]
 *   x[1] x_l [m]
 *   x[2] theta_m_dot [rad/s]
 *   x[3] x_l_dot [m/s]
 *   x[4] F_ext [N]
 * Inputs: tau_m [N*m]
 * Measured: theta_m [rad], x_s [m]
 * Estimated: F_ext [N]
 *
 * Use:
 *   #define FSEA_REAL float      (optional, before the include: float or double, default double)
 *   #include "fsea_observer.h"
 *   fsea_kf_t kf;   fsea_kf_init_from(&kf, theta_m, x_s);   (or fsea_kf_init(&kf): from zero)
 *   fsea_efo_t efo; fsea_efo_init_from(&efo, theta_m, x_s);   (or fsea_efo_init(&efo))
 *   every 0.001 s, with the samples of this period and the input held over it:
 *     F_kf  = fsea_kf_step(&kf, tau_m, theta_m, x_s);
 *     F_efo = fsea_efo_step(&efo, theta_m, x_s);
 *   (fsea_kf_update then fsea_kf_predict is the same filter in two calls.)
 *
 * init_from starts at rest at the first samples (the filters' fixed point for
 * constant samples and zero input), so a boot at any position gives no
 * spurious force; init starts from zero.
 *
 * Faults (status flags, they stay set until the next init or init_from):
 *   FSEA_STATUS_MEASUREMENT  a NaN or infinite sample;
 *   FSEA_STATUS_RANGE        a finite sample beyond its sensor's limit
 *                            (FSEA_LIMIT_THETA_M, FSEA_LIMIT_X_S);
 *     either way the correction is skipped: the KF estimate is the prediction,
 *     the EFO holds its last estimate;
 *   FSEA_STATUS_INPUT        a non-finite input: replaced by 0;
 *   FSEA_STATUS_STATE        the state left its bounds or became non-finite:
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
 * Portability: C99 and C++ (FSEA_INLINE is static inline), and C90
 * compilers such as Keil ARMCC 5 (FSEA_INLINE falls back to static
 * __inline; define it before the include to choose another). Status words
 * are uint_least8_t (<stdint.h>), the flags u-suffixed constants that fit it.
 *
 * MISRA C:2012 (cppcheck's misra addon, this header alone, float and double):
 * no mandatory and no required finding; advisory ones remain, among them
 * 12.1 operator precedence, 15.5 several returns, 2.5 unused macros, 17.8 a
 * non-finite input replaced in its parameter, 20.10 the ## of FSEA_LIT.
 * MISRA C:2012 deviations:
 *   Rule 5.6 (required): the typedef fsea_real is written in both
 *     fsea_observer.h and fsea_control.h under one guard, so that
 *     either header stands alone; a project that includes them in different
 *     translation units sees two identical definitions of one type.
 */
#ifndef FSEA_OBSERVER_H
#define FSEA_OBSERVER_H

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

#define FSEA_TS 0.001  /* sample time, s */
#define FSEA_N_STATES 5
#define FSEA_X_THETA_M 0
#define FSEA_X_X_L 1
#define FSEA_X_THETA_M_DOT 2
#define FSEA_X_X_L_DOT 3
#define FSEA_X_F_EXT 4
#define FSEA_STATUS_MEASUREMENT 1u
#define FSEA_STATUS_INPUT 2u
#define FSEA_STATUS_RANGE 4u
#define FSEA_STATUS_STATE 8u

/* Kalman filter. Between calls x holds x[k|k-1]; after update, x[k|k]. */
typedef struct {
    fsea_real x[5];
    uint_least8_t status;
} fsea_kf_t;

FSEA_INLINE void fsea_kf_init(fsea_kf_t *kf)
{
    kf->x[0] = FSEA_LIT(0.0, 0.0);
    kf->x[1] = FSEA_LIT(0.0, 0.0);
    kf->x[2] = FSEA_LIT(0.0, 0.0);
    kf->x[3] = FSEA_LIT(0.0, 0.0);
    kf->x[4] = FSEA_LIT(0.0, 0.0);
    kf->status = 0u;
}

/* Start at rest at the samples y: x[k|k-1] is the filter's fixed point for
 * constant y and zero input, so the next steps see no transient. Samples that
 * are not finite or beyond their limits start from zero, with the flag set. */
FSEA_INLINE void fsea_kf_init_from(fsea_kf_t *kf, fsea_real theta_m, fsea_real x_s)
{
    fsea_kf_init(kf);
    if (!(theta_m <= FSEA_LIMIT_THETA_M && theta_m >= -FSEA_LIMIT_THETA_M && x_s <= FSEA_LIMIT_X_S && x_s >= -FSEA_LIMIT_X_S)) {
        kf->status |= (FSEA_FINITE(theta_m) && FSEA_FINITE(x_s)) ? FSEA_STATUS_RANGE : FSEA_STATUS_MEASUREMENT;  /* init cleared it */
        return;
    }
    kf->x[0] = FSEA_LIT(0.9999999999999999, 1.0) * theta_m + FSEA_LIT(2.6047521935136255, 2.6047523) * x_s;
    kf->x[1] = FSEA_LIT(0.00012732365673542143, 1.2732366e-04) * theta_m + FSEA_LIT(1.000006151832304, 1.0000062) * x_s;
    kf->x[2] = FSEA_LIT(3894.3545822884075, 3.8943545e+03) * x_s;
    kf->x[3] = FSEA_LIT(0.0061685219151313055, 6.168522e-03) * x_s;
    kf->x[4] = FSEA_LIT(141376.906645772, 1.413769e+05) * x_s;
}

/* Correct with the samples y[k]; returns the estimate of F_ext at k. */
FSEA_INLINE fsea_real fsea_kf_update(fsea_kf_t *kf, fsea_real theta_m, fsea_real x_s)
{
    if (!(theta_m <= FSEA_LIMIT_THETA_M && theta_m >= -FSEA_LIMIT_THETA_M && x_s <= FSEA_LIMIT_X_S && x_s >= -FSEA_LIMIT_X_S)) {
        kf->status |= (FSEA_FINITE(theta_m) && FSEA_FINITE(x_s)) ? FSEA_STATUS_RANGE : FSEA_STATUS_MEASUREMENT;
        return kf->x[4];
    }
    {
        const fsea_real e0_ = theta_m - (kf->x[0]);
        const fsea_real e1_ = x_s - (kf->x[1] - FSEA_LIT(0.00012732365673542143, 1.2732366e-04) * kf->x[0]);
        kf->x[0] += FSEA_LIT(0.9604269278035544, 9.604269e-01) * e0_ - FSEA_LIT(2.770225905704866, 2.770226) * e1_;
        kf->x[1] += FSEA_LIT(8.046010661572737e-05, 8.046011e-05) * e0_ + FSEA_LIT(0.6291427747447969, 6.2914276e-01) * e1_;
        kf->x[2] += FSEA_LIT(1069.6319561115279, 1.069632e+03) * e0_ - FSEA_LIT(6016.140822912537, 6.0161406e+03) * e1_;
        kf->x[3] += FSEA_LIT(0.039085236535943285, 3.9085235e-02) * e0_ + FSEA_LIT(305.5298254549186, 3.0552982e+02) * e1_;
        kf->x[4] += FSEA_LIT(215.84156958110665, 2.1584157e+02) * e0_ + FSEA_LIT(1727259.2441850922, 1.7272592e+06) * e1_;
    }
    return kf->x[4];
}

/* Propagate to k+1 with the input held over the sample. */
FSEA_INLINE void fsea_kf_predict(fsea_kf_t *kf, fsea_real tau_m)
{
    if (!FSEA_FINITE(tau_m)) {
        kf->status |= FSEA_STATUS_INPUT;
        tau_m = FSEA_LIT(0.0, 0.0);
    }
    {
        const fsea_real x0_ = (FSEA_LIT(0.0006637973641604779, 6.637974e-04) * kf->x[3] + FSEA_LIT(8.30271299809171e-09, 8.302713e-09) * kf->x[4]) + ((FSEA_LIT(0.07787779684281541, 7.78778e-02) * tau_m + FSEA_LIT(0.999821694854902, 9.998217e-01) * kf->x[0]) + (FSEA_LIT(1.4004086095992012, 1.4004086) * kf->x[1] + FSEA_LIT(0.000995242603655339, 9.952426e-04) * kf->x[2]));
        const fsea_real x1_ = (FSEA_LIT(0.0009939515257657522, 9.939516e-04) * kf->x[3] + FSEA_LIT(2.263958723070362e-08, 2.2639588e-08) * kf->x[4]) + ((FSEA_LIT(8.302712998091707e-09, 8.302713e-09) * tau_m + FSEA_LIT(4.074301285310529e-07, 4.0743012e-07) * kf->x[0]) + (FSEA_LIT(0.9968000437705171, 9.9680007e-01) * kf->x[1] + FSEA_LIT(1.9310468775577526e-10, 1.9310469e-10) * kf->x[2]));
        const fsea_real x2_ = (FSEA_LIT(1.7897641598209697, 1.7897642) * kf->x[3] + FSEA_LIT(3.0172607461839895e-05, 3.0172607e-05) * kf->x[4]) + ((FSEA_LIT(155.50665682114672, 1.5550665e+02) * tau_m - FSEA_LIT(0.3557956877819785, 3.5579568e-01) * kf->x[0]) + (FSEA_LIT(2794.4193318396597, 2.7944194e+03) * kf->x[1] + FSEA_LIT(0.9904409529358658, 9.9044096e-01) * kf->x[2]));
        const fsea_real x3_ = (FSEA_LIT(0.9868606053465939, 9.8686063e-01) * kf->x[3] + FSEA_LIT(4.517961480753418e-05, 4.5179615e-05) * kf->x[4]) + ((FSEA_LIT(3.0172607461839895e-05, 3.0172607e-05) * tau_m + FSEA_LIT(0.0008130373733928889, 8.130374e-04) * kf->x[0]) + (-FSEA_LIT(6.385595530627752, 6.3855953) * kf->x[1] + FSEA_LIT(5.20658664675191e-07, 5.2065866e-07) * kf->x[2]));
        const fsea_real x4_ = kf->x[4];
        if (!(x0_ * x0_ <= FSEA_LIT(308071435264333.8, 3.0807143e+14) && x1_ * x1_ <= FSEA_LIT(2662100109.68663, 2.6621002e+09) && x2_ * x2_ <= FSEA_LIT(1.5271557831959377e+20, 1.5271559e+20) && x3_ * x3_ <= FSEA_LIT(712919483950349.5, 7.129195e+14) && x4_ * x4_ <= FSEA_LIT(1.6704175942120189e+22, 1.6704176e+22))) {
            /* restart at rest at the filtered samples C x[k|k] (the call reads them first) */
            const uint_least8_t status_ = kf->status | FSEA_STATUS_STATE;
            fsea_kf_init_from(kf, kf->x[0], kf->x[1] - FSEA_LIT(0.00012732365673542143, 1.2732366e-04) * kf->x[0]);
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
#define FSEA_COLD_ static __attribute__((__noinline__, __cold__, __unused__))
#else
#define FSEA_COLD_ FSEA_INLINE
#endif

/* The fused step's slow path, when its one test fails: rejected samples, or
 * the same filter in two calls, which replace a non-finite input by 0 and
 * restart a state out of its bounds (a false alarm costs only time). */
FSEA_COLD_ fsea_real fsea_kf_step_fault_(fsea_kf_t *kf, fsea_real tau_m, fsea_real theta_m, fsea_real x_s)
{
    fsea_real estimate_;
    if (!(theta_m <= FSEA_LIMIT_THETA_M && theta_m >= -FSEA_LIMIT_THETA_M && x_s <= FSEA_LIMIT_X_S && x_s >= -FSEA_LIMIT_X_S)) {
        kf->status |= (FSEA_FINITE(theta_m) && FSEA_FINITE(x_s)) ? FSEA_STATUS_RANGE : FSEA_STATUS_MEASUREMENT;
        estimate_ = kf->x[4];
        fsea_kf_predict(kf, tau_m);
        return estimate_;
    }
    estimate_ = fsea_kf_update(kf, theta_m, x_s);
    fsea_kf_predict(kf, tau_m);
    /* only a corrupted state gives an estimate out of its bound: the one at rest instead */
    if (!(estimate_ * estimate_ <= FSEA_LIT(1.6704175942120189e+22, 1.6704176e+22))) {
        return kf->x[4];
    }
    return estimate_;
}

/* Update with y[k], then predict with u[k]; returns the estimate at k.
 * Fused: x[k+1|k] = Ad x + (Ad M) e + Bd u with e = y - C x. */
FSEA_INLINE fsea_real fsea_kf_step(fsea_kf_t *kf, fsea_real tau_m, fsea_real theta_m, fsea_real x_s)
{
    fsea_real estimate_;
    {
        const fsea_real e0_ = theta_m - (kf->x[0]);
        const fsea_real e1_ = x_s - (kf->x[1] - FSEA_LIT(0.00012732365673542143, 1.2732366e-04) * kf->x[0]);
        const fsea_real x0_ = ((FSEA_LIT(0.07787779684281541, 7.78778e-02) * tau_m + FSEA_LIT(0.999821694854902, 9.998217e-01) * kf->x[0]) + (FSEA_LIT(1.4004086095992012, 1.4004086) * kf->x[1] + FSEA_LIT(0.000995242603655339, 9.952426e-04) * kf->x[2])) + ((FSEA_LIT(0.0006637973641604779, 6.637974e-04) * kf->x[3] + FSEA_LIT(8.30271299809171e-09, 8.302713e-09) * kf->x[4]) + (FSEA_LIT(2.024939385467856, 2.0249393) * e0_ - FSEA_LIT(7.659043827718542, 7.659044) * e1_));
        const fsea_real x1_ = ((FSEA_LIT(8.302712998091707e-09, 8.302713e-09) * tau_m + FSEA_LIT(4.074301285310529e-07, 4.0743012e-07) * kf->x[0]) + (FSEA_LIT(0.9968000437705171, 9.9680007e-01) * kf->x[1] + FSEA_LIT(1.9310468775577526e-10, 1.9310469e-10) * kf->x[2])) + ((FSEA_LIT(0.0009939515257657522, 9.939516e-04) * kf->x[3] + FSEA_LIT(2.263958723070362e-08, 2.2639588e-08) * kf->x[4]) + (FSEA_LIT(0.0001245358901402353, 1.2453589e-04) * e0_ + FSEA_LIT(0.969913527491654, 9.6991354e-01) * e1_));
        const fsea_real x2_ = ((FSEA_LIT(155.50665682114672, 1.5550665e+02) * tau_m - FSEA_LIT(0.3557956877819785, 3.5579568e-01) * kf->x[0]) + (FSEA_LIT(2794.4193318396597, 2.7944194e+03) * kf->x[1] + FSEA_LIT(0.9904409529358658, 9.9044096e-01) * kf->x[2])) + ((FSEA_LIT(1.7897641598209697, 1.7897642) * kf->x[3] + FSEA_LIT(3.0172607461839895e-05, 3.0172607e-05) * kf->x[4]) + (FSEA_LIT(1059.3668832782655, 1.059367e+03) * e0_ - FSEA_LIT(3600.6156364611197, 3.6006157e+03) * e1_));
        const fsea_real x3_ = ((FSEA_LIT(3.0172607461839895e-05, 3.0172607e-05) * tau_m + FSEA_LIT(0.0008130373733928889, 8.130374e-04) * kf->x[0]) + (-FSEA_LIT(6.385595530627752, 6.3855953) * kf->x[1] + FSEA_LIT(5.20658664675191e-07, 5.2065866e-07) * kf->x[2])) + ((FSEA_LIT(0.9868606053465939, 9.8686063e-01) * kf->x[3] + FSEA_LIT(4.517961480753418e-05, 4.5179615e-05) * kf->x[4]) + (FSEA_LIT(0.04914730959658471, 4.9147308e-02) * e0_ + FSEA_LIT(375.52941988133665, 3.7552942e+02) * e1_));
        const fsea_real x4_ = FSEA_LIT(1727259.2441850922, 1.7272592e+06) * e1_ + (kf->x[4] + FSEA_LIT(215.84156958110665, 2.1584157e+02) * e0_);
        /* one test on the fast path, after the step: every sample within its limit
         * and every new state within its bound (a non-finite input leaves NaN
         * in the new state); the slow path tests each on its own */
        const fsea_real test_ = theta_m * FSEA_LIT(2.6646233031126e+302, 5.043821e+32) + x_s * FSEA_LIT(6.85765508599211e+304, 1.2980741e+35) + x0_ * FSEA_LIT(1.0242119625074796e+301, 1.9387138e+31) + x1_ * FSEA_LIT(3.484202341333742e+303, 6.595189e+33) + x2_ * FSEA_LIT(1.4547015090255306e+298, 2.7535803e+28) + x3_ * FSEA_LIT(6.73279386220685e+300, 1.2744393e+31) + x4_ * FSEA_LIT(1.3909228190073117e+297, 2.6328548e+27);
        estimate_ = x4_;  /* a random walk predicts itself: x[k+1|k] = x[k|k] */
        if (!(FSEA_FINITE(test_))) {
            return fsea_kf_step_fault_(kf, tau_m, theta_m, x_s);
        }
        kf->x[0] = x0_;
        kf->x[1] = x1_;
        kf->x[2] = x2_;
        kf->x[3] = x3_;
        kf->x[4] = x4_;
    }
    return estimate_;
}

/* Kalman filter, runtime form: the same filter as fsea_kf_step, with its
 * matrices read from a gains struct, so firmware can load gains designed for
 * other parameter values or another sample time without a rebuild
 * (`rfsea-gen gains TOPOLOGY --param NAME=VALUE --sample-time T` prints a
 * fsea_kf_gains_t; fsea_kf_default_gains is the design above). The
 * state is a fsea_kf_t, with the same status flags:
 *   fsea_kfg_init_from(&kf, &gains, theta_m, x_s);   (or fsea_kfg_init(&kf))
 *   F_kf = fsea_kfg_step(&kf, &gains, tau_m, theta_m, x_s);
 *   (fsea_kfg_update then fsea_kfg_predict is the same filter in two calls.)
 * The literal fsea_kf_step is the faster: use it when the gains are fixed.
 * A struct from other parameter values is only as good as that design: the
 * same states, inputs and outputs, in the same order. */
typedef struct {
    fsea_real Ad[5][5];  /* state transition (zero-order hold) */
    fsea_real AM[5][2];  /* fused step's innovation gain, Ad M */
    fsea_real Bd[5][1];  /* input matrix (zero-order hold) */
    fsea_real C[2][5];  /* measurement matrix: the innovation e = y - C x */
    fsea_real M[5][2];  /* update gain: x[k|k] = x[k|k-1] + M e */
    fsea_real rest[5][2];  /* init_from: x[k|k-1] = rest y */
    fsea_real limit[2];  /* sensor limits: a sample beyond is a fault */
    fsea_real bound_square[5];  /* squared state bounds: a state beyond is a fault */
} fsea_kf_gains_t;

/* The gains of fsea_kf_step, the design of the topology file. */
static const fsea_kf_gains_t fsea_kf_default_gains = {
    {  /* Ad: state transition (zero-order hold) */
        {FSEA_LIT(0.999821694854902, 9.998217e-01), FSEA_LIT(1.4004086095992012, 1.4004086), FSEA_LIT(0.000995242603655339, 9.952426e-04), FSEA_LIT(0.0006637973641604779, 6.637974e-04), FSEA_LIT(8.30271299809171e-09, 8.302713e-09)},
        {FSEA_LIT(4.074301285310529e-07, 4.0743012e-07), FSEA_LIT(0.9968000437705171, 9.9680007e-01), FSEA_LIT(1.9310468775577526e-10, 1.9310469e-10), FSEA_LIT(0.0009939515257657522, 9.939516e-04), FSEA_LIT(2.263958723070362e-08, 2.2639588e-08)},
        {FSEA_LIT(-0.3557956877819785, -3.5579568e-01), FSEA_LIT(2794.4193318396597, 2.7944194e+03), FSEA_LIT(0.9904409529358658, 9.9044096e-01), FSEA_LIT(1.7897641598209697, 1.7897642), FSEA_LIT(3.0172607461839895e-05, 3.0172607e-05)},
        {FSEA_LIT(0.0008130373733928889, 8.130374e-04), FSEA_LIT(-6.385595530627752, -6.3855953), FSEA_LIT(5.20658664675191e-07, 5.2065866e-07), FSEA_LIT(0.9868606053465939, 9.8686063e-01), FSEA_LIT(4.517961480753418e-05, 4.5179615e-05)},
        {FSEA_LIT(0.0, 0.0), FSEA_LIT(0.0, 0.0), FSEA_LIT(0.0, 0.0), FSEA_LIT(0.0, 0.0), FSEA_LIT(1.0, 1.0)}
    },
    {  /* AM: fused step's innovation gain, Ad M */
        {FSEA_LIT(2.024939385467856, 2.0249393), FSEA_LIT(-7.659043827718542, -7.659044)},
        {FSEA_LIT(0.0001245358901402353, 1.2453589e-04), FSEA_LIT(0.969913527491654, 9.6991354e-01)},
        {FSEA_LIT(1059.3668832782655, 1.059367e+03), FSEA_LIT(-3600.6156364611197, -3.6006157e+03)},
        {FSEA_LIT(0.04914730959658471, 4.9147308e-02), FSEA_LIT(375.52941988133665, 3.7552942e+02)},
        {FSEA_LIT(215.84156958110665, 2.1584157e+02), FSEA_LIT(1727259.2441850922, 1.7272592e+06)}
    },
    {  /* Bd: input matrix (zero-order hold) */
        {FSEA_LIT(0.07787779684281541, 7.78778e-02)},
        {FSEA_LIT(8.302712998091707e-09, 8.302713e-09)},
        {FSEA_LIT(155.50665682114672, 1.5550665e+02)},
        {FSEA_LIT(3.0172607461839895e-05, 3.0172607e-05)},
        {FSEA_LIT(0.0, 0.0)}
    },
    {  /* C: measurement matrix: the innovation e = y - C x */
        {FSEA_LIT(1.0, 1.0), FSEA_LIT(0.0, 0.0), FSEA_LIT(0.0, 0.0), FSEA_LIT(0.0, 0.0), FSEA_LIT(0.0, 0.0)},
        {FSEA_LIT(-0.00012732365673542143, -1.2732366e-04), FSEA_LIT(1.0, 1.0), FSEA_LIT(0.0, 0.0), FSEA_LIT(0.0, 0.0), FSEA_LIT(0.0, 0.0)}
    },
    {  /* M: update gain: x[k|k] = x[k|k-1] + M e */
        {FSEA_LIT(0.9604269278035544, 9.604269e-01), FSEA_LIT(-2.770225905704866, -2.770226)},
        {FSEA_LIT(8.046010661572737e-05, 8.046011e-05), FSEA_LIT(0.6291427747447969, 6.2914276e-01)},
        {FSEA_LIT(1069.6319561115279, 1.069632e+03), FSEA_LIT(-6016.140822912537, -6.0161406e+03)},
        {FSEA_LIT(0.039085236535943285, 3.9085235e-02), FSEA_LIT(305.5298254549186, 3.0552982e+02)},
        {FSEA_LIT(215.84156958110665, 2.1584157e+02), FSEA_LIT(1727259.2441850922, 1.7272592e+06)}
    },
    {  /* rest: init_from: x[k|k-1] = rest y */
        {FSEA_LIT(0.9999999999999999, 1.0), FSEA_LIT(2.6047521935136255, 2.6047523)},
        {FSEA_LIT(0.00012732365673542143, 1.2732366e-04), FSEA_LIT(1.000006151832304, 1.0000062)},
        {FSEA_LIT(0.0, 0.0), FSEA_LIT(3894.3545822884075, 3.8943545e+03)},
        {FSEA_LIT(0.0, 0.0), FSEA_LIT(0.0061685219151313055, 6.168522e-03)},
        {FSEA_LIT(0.0, 0.0), FSEA_LIT(141376.906645772, 1.413769e+05)}
    },
    {FSEA_LIT(674651.8852261009, 6.746519e+05), FSEA_LIT(2621.44, 2.62144e+03)},  /* limit: sensor limits: a sample beyond is a fault */
    {FSEA_LIT(308071435264333.8, 3.0807143e+14), FSEA_LIT(2662100109.68663, 2.6621002e+09), FSEA_LIT(1.5271557831959377e+20, 1.5271559e+20), FSEA_LIT(712919483950349.5, 7.129195e+14), FSEA_LIT(1.6704175942120189e+22, 1.6704176e+22)}  /* bound_square: squared state bounds: a state beyond is a fault */
};

FSEA_INLINE void fsea_kfg_init(fsea_kf_t *kf)
{
    fsea_kf_init(kf);
}

/* every sample within its sensor limit (false for NaN too) */
FSEA_INLINE int fsea_kfg_within_(const fsea_kf_gains_t *gains, const fsea_real y_[2])
{
    int j_;
    for (j_ = 0; j_ < 2; ++j_) {
        if (!(y_[j_] <= gains->limit[j_] && y_[j_] >= -gains->limit[j_])) {
            return 0;
        }
    }
    return 1;
}

FSEA_INLINE int fsea_kfg_finite_(const fsea_real y_[2])
{
    int j_;
    for (j_ = 0; j_ < 2; ++j_) {
        if (!FSEA_FINITE(y_[j_])) {
            return 0;
        }
    }
    return 1;
}

/* flag samples that within_ refused: beyond a limit, or not finite */
FSEA_INLINE void fsea_kfg_reject_(fsea_kf_t *kf, const fsea_real y_[2])
{
    if (fsea_kfg_finite_(y_) != 0) {
        kf->status |= FSEA_STATUS_RANGE;
    } else {
        kf->status |= FSEA_STATUS_MEASUREMENT;
    }
}

/* x = rest y at samples within their limits, else zero; the status is the caller's */
FSEA_INLINE void fsea_kfg_restart_(fsea_kf_t *kf, const fsea_kf_gains_t *gains, const fsea_real y_[2])
{
    const int within_ = fsea_kfg_within_(gains, y_);
    int i_, j_;
    for (i_ = 0; i_ < 5; ++i_) {
        fsea_real x_ = FSEA_LIT(0.0, 0.0);
        if (within_ != 0) {
            for (j_ = 0; j_ < 2; ++j_) {
                x_ += gains->rest[i_][j_] * y_[j_];
            }
        }
        kf->x[i_] = x_;
    }
}

/* Start at rest at the samples y, as fsea_kf_init_from. */
FSEA_INLINE void fsea_kfg_init_from(fsea_kf_t *kf, const fsea_kf_gains_t *gains, fsea_real theta_m, fsea_real x_s)
{
    fsea_real y_[2];
    y_[0] = theta_m;
    y_[1] = x_s;
    fsea_kf_init(kf);
    if (fsea_kfg_within_(gains, y_) == 0) {
        fsea_kfg_reject_(kf, y_);   /* on the status 0 of init */
        return;
    }
    fsea_kfg_restart_(kf, gains, y_);
}

/* the innovation e = y - C x */
FSEA_INLINE void fsea_kfg_innovation_(const fsea_kf_t *kf, const fsea_kf_gains_t *gains, const fsea_real y_[2], fsea_real e_[2])
{
    int i_, j_;
    for (j_ = 0; j_ < 2; ++j_) {
        fsea_real c_ = FSEA_LIT(0.0, 0.0);
        for (i_ = 0; i_ < 5; ++i_) {
            c_ += gains->C[j_][i_] * kf->x[i_];
        }
        e_[j_] = y_[j_] - c_;
    }
}

FSEA_INLINE fsea_real fsea_kfg_update_(fsea_kf_t *kf, const fsea_kf_gains_t *gains, const fsea_real y_[2])
{
    fsea_real e_[2];
    int i_, j_;
    if (fsea_kfg_within_(gains, y_) == 0) {
        fsea_kfg_reject_(kf, y_);
        return kf->x[4];
    }
    fsea_kfg_innovation_(kf, gains, y_, e_);
    for (i_ = 0; i_ < 5; ++i_) {
        for (j_ = 0; j_ < 2; ++j_) {
            kf->x[i_] += gains->M[i_][j_] * e_[j_];
        }
    }
    return kf->x[4];
}

FSEA_INLINE void fsea_kfg_predict_(fsea_kf_t *kf, const fsea_kf_gains_t *gains, const fsea_real u_[1])
{
    fsea_real x_[5];
    int i_, k_;
    fsea_real v_[1];
    for (k_ = 0; k_ < 1; ++k_) {
        v_[k_] = u_[k_];
        if (!FSEA_FINITE(v_[k_])) {
            kf->status |= FSEA_STATUS_INPUT;
            v_[k_] = FSEA_LIT(0.0, 0.0);
        }
    }
    for (i_ = 0; i_ < 5; ++i_) {
        fsea_real s_ = FSEA_LIT(0.0, 0.0);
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
            fsea_real y_[2];
            int j_;
            for (j_ = 0; j_ < 2; ++j_) {
                y_[j_] = FSEA_LIT(0.0, 0.0);
                for (k_ = 0; k_ < 5; ++k_) {
                    y_[j_] += gains->C[j_][k_] * kf->x[k_];
                }
            }
            fsea_kfg_restart_(kf, gains, y_);
            kf->status |= FSEA_STATUS_STATE;
            return;
        }
    }
    for (i_ = 0; i_ < 5; ++i_) {
        kf->x[i_] = x_[i_];
    }
}

/* Correct with the samples y[k], as fsea_kf_update. */
FSEA_INLINE fsea_real fsea_kfg_update(fsea_kf_t *kf, const fsea_kf_gains_t *gains, fsea_real theta_m, fsea_real x_s)
{
    fsea_real y_[2];
    y_[0] = theta_m;
    y_[1] = x_s;
    return fsea_kfg_update_(kf, gains, y_);
}

/* Propagate to k+1 with the input held over the sample, as fsea_kf_predict. */
FSEA_INLINE void fsea_kfg_predict(fsea_kf_t *kf, const fsea_kf_gains_t *gains, fsea_real tau_m)
{
    fsea_real u_[1];
    u_[0] = tau_m;
    fsea_kfg_predict_(kf, gains, u_);
}

/* The step's slow path, as fsea_kf_step's: rejected samples, or update then predict. */
FSEA_INLINE fsea_real fsea_kfg_step_fault_(fsea_kf_t *kf, const fsea_kf_gains_t *gains, const fsea_real u_[1], const fsea_real y_[2])
{
    fsea_real estimate_;
    if (fsea_kfg_within_(gains, y_) == 0) {
        fsea_kfg_reject_(kf, y_);
        estimate_ = kf->x[4];
        fsea_kfg_predict_(kf, gains, u_);
        return estimate_;
    }
    estimate_ = fsea_kfg_update_(kf, gains, y_);
    fsea_kfg_predict_(kf, gains, u_);
    /* only a corrupted state gives an estimate out of its bound: the one at rest instead */
    if (!(estimate_ * estimate_ <= gains->bound_square[4])) {
        return kf->x[4];
    }
    return estimate_;
}

/* Update with y[k], then predict with u[k]; returns the estimate of F_ext at k.
 * Fused: x[k+1|k] = Ad x + AM e + Bd u with e = y - C x, as fsea_kf_step. */
FSEA_INLINE fsea_real fsea_kfg_step(fsea_kf_t *kf, const fsea_kf_gains_t *gains, fsea_real tau_m, fsea_real theta_m, fsea_real x_s)
{
    fsea_real u_[1];
    fsea_real y_[2], e_[2], x_[5], estimate_;
    int i_, j_, ok_;
    u_[0] = tau_m;
    y_[0] = theta_m;
    y_[1] = x_s;
    fsea_kfg_innovation_(kf, gains, y_, e_);
    estimate_ = kf->x[4];
    for (j_ = 0; j_ < 2; ++j_) {
        estimate_ += gains->M[4][j_] * e_[j_];
    }
    ok_ = fsea_kfg_within_(gains, y_);
    for (i_ = 0; i_ < 5; ++i_) {
        fsea_real s_ = FSEA_LIT(0.0, 0.0);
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
        return fsea_kfg_step_fault_(kf, gains, u_, y_);
    }
    for (i_ = 0; i_ < 5; ++i_) {
        kf->x[i_] = x_[i_];
    }
    return estimate_;
}

/* External force observer: one Q filter per measured signal. */
typedef struct {
    fsea_real xi[2][2];
    fsea_real estimate[1];
    uint_least8_t status;
} fsea_efo_t;

FSEA_INLINE void fsea_efo_init(fsea_efo_t *efo)
{
    efo->xi[0][0] = FSEA_LIT(0.0, 0.0);
    efo->xi[0][1] = FSEA_LIT(0.0, 0.0);
    efo->xi[1][0] = FSEA_LIT(0.0, 0.0);
    efo->xi[1][1] = FSEA_LIT(0.0, 0.0);
    efo->estimate[0] = FSEA_LIT(0.0, 0.0);
    efo->status = 0u;
}

/* Start at rest at the samples y: every Q filter at its constant signal, the
 * estimate the static one. Samples that are not finite or beyond their limits
 * start from zero, with the flag set. */
FSEA_INLINE void fsea_efo_init_from(fsea_efo_t *efo, fsea_real theta_m, fsea_real x_s)
{
    fsea_efo_init(efo);
    if (!(theta_m <= FSEA_LIMIT_THETA_M && theta_m >= -FSEA_LIMIT_THETA_M && x_s <= FSEA_LIMIT_X_S && x_s >= -FSEA_LIMIT_X_S)) {
        efo->status |= (FSEA_FINITE(theta_m) && FSEA_FINITE(x_s)) ? FSEA_STATUS_RANGE : FSEA_STATUS_MEASUREMENT;  /* init cleared it */
        return;
    }
    efo->xi[0][0] = FSEA_LIT(0.9999999999999993, 1.0) * theta_m;
    efo->xi[1][0] = FSEA_LIT(0.9999999999999993, 1.0) * x_s;
    efo->estimate[0] = FSEA_LIT(141350.00000000023, 1.4135e+05) * x_s;
}/* The EFO step's slow path, when its one test fails: every sample and state
 * tested on its own; rejected samples, or a restart at rest at the samples
 * when a state left its bounds (a false alarm costs only time). */
FSEA_COLD_ fsea_real fsea_efo_step_fault_(fsea_efo_t *efo, fsea_real theta_m, fsea_real x_s)
{
    if (!(theta_m <= FSEA_LIMIT_THETA_M && theta_m >= -FSEA_LIMIT_THETA_M && x_s <= FSEA_LIMIT_X_S && x_s >= -FSEA_LIMIT_X_S)) {
        efo->status |= (FSEA_FINITE(theta_m) && FSEA_FINITE(x_s)) ? FSEA_STATUS_RANGE : FSEA_STATUS_MEASUREMENT;
        return efo->estimate[0];
    }
    {
        const fsea_real estimate0_ = (-FSEA_LIT(0.7643172786042255, 7.643173e-01) * efo->xi[0][1] + (FSEA_LIT(59.68549028735015, 5.968549e+01) * theta_m - FSEA_LIT(59.68549028736383, 5.968549e+01) * efo->xi[0][0])) + (-FSEA_LIT(5924.998071351941, 5.924998e+03) * efo->xi[1][1] + (FSEA_LIT(469731.5082580884, 4.697315e+05) * x_s - FSEA_LIT(328381.5082580884, 3.283815e+05) * efo->xi[1][0]));
        const fsea_real n0_0_ = FSEA_LIT(0.0008596618120777663, 8.596618e-04) * efo->xi[0][1] + (FSEA_LIT(0.010605652504914027, 1.0605653e-02) * theta_m + FSEA_LIT(0.9893943474950859, 9.8939437e-01) * efo->xi[0][0]);
        const fsea_real n0_1_ = FSEA_LIT(0.7193236241555615, 7.1932364e-01) * efo->xi[0][1] + (FSEA_LIT(21.211305009828294, 2.1211306e+01) * theta_m - FSEA_LIT(21.211305009828294, 2.1211306e+01) * efo->xi[0][0]);
        const fsea_real n1_0_ = FSEA_LIT(0.0008596618120777663, 8.596618e-04) * efo->xi[1][1] + (FSEA_LIT(0.010605652504914027, 1.0605653e-02) * x_s + FSEA_LIT(0.9893943474950859, 9.8939437e-01) * efo->xi[1][0]);
        const fsea_real n1_1_ = FSEA_LIT(0.7193236241555615, 7.1932364e-01) * efo->xi[1][1] + (FSEA_LIT(21.211305009828294, 2.1211306e+01) * x_s - FSEA_LIT(21.211305009828294, 2.1211306e+01) * efo->xi[1][0]);
        if (!(n0_0_ * n0_0_ <= FSEA_LIT(29129930639304.13, 2.912993e+13) && n0_1_ * n0_1_ <= FSEA_LIT(3.9105751480082214e+17, 3.9105753e+17) && n1_0_ * n1_0_ <= FSEA_LIT(439804651.1103953, 4.3980464e+08) && n1_1_ * n1_1_ <= FSEA_LIT(5904199223496.068, 5.904199e+12))) {
            const uint_least8_t status_ = efo->status | FSEA_STATUS_STATE;
            fsea_efo_init_from(efo, theta_m, x_s);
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
FSEA_INLINE fsea_real fsea_efo_step(fsea_efo_t *efo, fsea_real theta_m, fsea_real x_s)
{
    {
        const fsea_real estimate0_ = (-FSEA_LIT(0.7643172786042255, 7.643173e-01) * efo->xi[0][1] + (FSEA_LIT(59.68549028735015, 5.968549e+01) * theta_m - FSEA_LIT(59.68549028736383, 5.968549e+01) * efo->xi[0][0])) + (-FSEA_LIT(5924.998071351941, 5.924998e+03) * efo->xi[1][1] + (FSEA_LIT(469731.5082580884, 4.697315e+05) * x_s - FSEA_LIT(328381.5082580884, 3.283815e+05) * efo->xi[1][0]));
        const fsea_real n0_0_ = FSEA_LIT(0.0008596618120777663, 8.596618e-04) * efo->xi[0][1] + (FSEA_LIT(0.010605652504914027, 1.0605653e-02) * theta_m + FSEA_LIT(0.9893943474950859, 9.8939437e-01) * efo->xi[0][0]);
        const fsea_real n0_1_ = FSEA_LIT(0.7193236241555615, 7.1932364e-01) * efo->xi[0][1] + (FSEA_LIT(21.211305009828294, 2.1211306e+01) * theta_m - FSEA_LIT(21.211305009828294, 2.1211306e+01) * efo->xi[0][0]);
        const fsea_real n1_0_ = FSEA_LIT(0.0008596618120777663, 8.596618e-04) * efo->xi[1][1] + (FSEA_LIT(0.010605652504914027, 1.0605653e-02) * x_s + FSEA_LIT(0.9893943474950859, 9.8939437e-01) * efo->xi[1][0]);
        const fsea_real n1_1_ = FSEA_LIT(0.7193236241555615, 7.1932364e-01) * efo->xi[1][1] + (FSEA_LIT(21.211305009828294, 2.1211306e+01) * x_s - FSEA_LIT(21.211305009828294, 2.1211306e+01) * efo->xi[1][0]);
        /* one test on the fast path: every sample within its limit and every
         * new filter state within its bound; the slow path tests each on its own */
        const fsea_real test_ = theta_m * FSEA_LIT(2.6646233031126e+302, 5.043821e+32) + x_s * FSEA_LIT(6.85765508599211e+304, 1.2980741e+35) + n0_0_ * FSEA_LIT(3.3307791288907685e+301, 6.3047764e+31) + n0_1_ * FSEA_LIT(2.8747179577546977e+299, 5.441506e+29) + n1_0_ * FSEA_LIT(8.572068857490184e+303, 1.6225926e+34) + n1_1_ * FSEA_LIT(7.398353155870566e+301, 1.400422e+32);
        if (!(FSEA_FINITE(test_))) {
            return fsea_efo_step_fault_(efo, theta_m, x_s);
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

#endif /* FSEA_OBSERVER_H */
