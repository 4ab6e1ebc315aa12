/* rfsea_observer.h: generated from templates/observer.h.j2 by rfsea-gen 0.1.0.
 * Do not edit: change the topology file and run `rfsea-gen generate rfsea.toml`.
 *
 * Reaction-force-sensing SEA, unlumped model: the motor housing floats on the spring
 * Topology file rfsea.toml, sha256 896713506f6d8ab11a3834d37db044faa7931000bbc518ec727ebc01a0f35df9
 * Model: linear, exact; sample time 0.001 s (1000.0 Hz).
 *
 * Observers of the external force:
 *   - a steady-state Kalman filter in filtered (current-estimate) form, on the
 *     augmented model discretised with a zero-order hold on the inputs
 *     (spectral radius of the error dynamics 0.8014446016758235);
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
 *   #define RFSEA_REAL float      (optional, before the include: float or double, default double)
 *   #include "rfsea_observer.h"
 *   rfsea_kf_t kf;   rfsea_kf_init_from(&kf, theta_m, x_s);   (or rfsea_kf_init(&kf): from zero)
 *   rfsea_efo_t efo; rfsea_efo_init_from(&efo, theta_m, x_s);   (or rfsea_efo_init(&efo))
 *   every 0.001 s, with the samples of this period and the input held over it:
 *     F_kf  = rfsea_kf_step(&kf, tau_m, theta_m, x_s);
 *     F_efo = rfsea_efo_step(&efo, theta_m, x_s);
 *   (rfsea_kf_update then rfsea_kf_predict is the same filter in two calls.)
 *
 * init_from starts at rest at the first samples (the filters' fixed point for
 * constant samples and zero input), so a boot at any position gives no
 * spurious force; init starts from zero.
 *
 * Faults (status flags, they stay set until the next init or init_from):
 *   RFSEA_STATUS_MEASUREMENT  a NaN or infinite sample;
 *   RFSEA_STATUS_RANGE        a finite sample beyond its sensor's limit
 *                            (RFSEA_LIMIT_THETA_M, RFSEA_LIMIT_X_S);
 *     either way the correction is skipped: the KF estimate is the prediction,
 *     the EFO holds its last estimate;
 *   RFSEA_STATUS_INPUT        a non-finite input: replaced by 0;
 *   RFSEA_STATUS_STATE        the state left its bounds or became non-finite:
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
 * Portability: C99 and C++ (RFSEA_INLINE is static inline), and C90
 * compilers such as Keil ARMCC 5 (RFSEA_INLINE falls back to static
 * __inline; define it before the include to choose another). Status words
 * are uint_least8_t (<stdint.h>), the flags u-suffixed constants that fit it.
 *
 * MISRA C:2012 (cppcheck's misra addon, this header alone, float and double):
 * no mandatory and no required finding; advisory ones remain, among them
 * 12.1 operator precedence, 15.5 several returns, 2.5 unused macros, 17.8 a
 * non-finite input replaced in its parameter, 20.10 the ## of RFSEA_LIT.
 * MISRA C:2012 deviations:
 *   Rule 5.6 (required): the typedef rfsea_real is written in both
 *     rfsea_observer.h and rfsea_control.h under one guard, so that
 *     either header stands alone; a project that includes them in different
 *     translation units sees two identical definitions of one type.
 */
#ifndef RFSEA_OBSERVER_H
#define RFSEA_OBSERVER_H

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

#define RFSEA_TS 0.001  /* sample time, s */
#define RFSEA_N_STATES 5
#define RFSEA_X_THETA_M 0
#define RFSEA_X_X_S 1
#define RFSEA_X_THETA_M_DOT 2
#define RFSEA_X_X_S_DOT 3
#define RFSEA_X_F_EXT 4
#define RFSEA_STATUS_MEASUREMENT 1u
#define RFSEA_STATUS_INPUT 2u
#define RFSEA_STATUS_RANGE 4u
#define RFSEA_STATUS_STATE 8u

/* Kalman filter. Between calls x holds x[k|k-1]; after update, x[k|k]. */
typedef struct {
    rfsea_real x[5];
    uint_least8_t status;
} rfsea_kf_t;

RFSEA_INLINE void rfsea_kf_init(rfsea_kf_t *kf)
{
    kf->x[0] = RFSEA_LIT(0.0, 0.0);
    kf->x[1] = RFSEA_LIT(0.0, 0.0);
    kf->x[2] = RFSEA_LIT(0.0, 0.0);
    kf->x[3] = RFSEA_LIT(0.0, 0.0);
    kf->x[4] = RFSEA_LIT(0.0, 0.0);
    kf->status = 0u;
}

/* Start at rest at the samples y: x[k|k-1] is the filter's fixed point for
 * constant y and zero input, so the next steps see no transient. Samples that
 * are not finite or beyond their limits start from zero, with the flag set. */
RFSEA_INLINE void rfsea_kf_init_from(rfsea_kf_t *kf, rfsea_real theta_m, rfsea_real x_s)
{
    rfsea_kf_init(kf);
    if (!(theta_m <= RFSEA_LIMIT_THETA_M && theta_m >= -RFSEA_LIMIT_THETA_M && x_s <= RFSEA_LIMIT_X_S && x_s >= -RFSEA_LIMIT_X_S)) {
        kf->status |= (RFSEA_FINITE(theta_m) && RFSEA_FINITE(x_s)) ? RFSEA_STATUS_RANGE : RFSEA_STATUS_MEASUREMENT;  /* init cleared it */
        return;
    }
    kf->x[0] = theta_m + RFSEA_LIT(2.567899658751937, 2.5678997) * x_s;
    kf->x[1] = RFSEA_LIT(0.9996551654903024, 9.996552e-01) * x_s;
    kf->x[2] = RFSEA_LIT(3831.4923383482605, 3.8314924e+03) * x_s;
    kf->x[3] = -RFSEA_LIT(0.39482250077419, 3.948225e-01) * x_s;
    kf->x[4] = RFSEA_LIT(140898.47168579113, 1.4089847e+05) * x_s;
}

/* Correct with the samples y[k]; returns the estimate of F_ext at k. */
RFSEA_INLINE rfsea_real rfsea_kf_update(rfsea_kf_t *kf, rfsea_real theta_m, rfsea_real x_s)
{
    if (!(theta_m <= RFSEA_LIMIT_THETA_M && theta_m >= -RFSEA_LIMIT_THETA_M && x_s <= RFSEA_LIMIT_X_S && x_s >= -RFSEA_LIMIT_X_S)) {
        kf->status |= (RFSEA_FINITE(theta_m) && RFSEA_FINITE(x_s)) ? RFSEA_STATUS_RANGE : RFSEA_STATUS_MEASUREMENT;
        return kf->x[4];
    }
    {
        const rfsea_real e0_ = theta_m - (kf->x[0]);
        const rfsea_real e1_ = x_s - (kf->x[1]);
        kf->x[0] += RFSEA_LIT(0.9596291097903333, 9.596291e-01) * e0_ - RFSEA_LIT(1.748059081194406, 1.748059) * e1_;
        kf->x[1] += -RFSEA_LIT(2.6392253515624157e-05, 2.6392254e-05) * e0_ + RFSEA_LIT(0.5834016741764813, 5.834017e-01) * e1_;
        kf->x[2] += RFSEA_LIT(1066.1199720916354, 1.06612e+03) * e0_ + RFSEA_LIT(19.69875071464503, 1.9698751e+01) * e1_;
        kf->x[3] += -RFSEA_LIT(0.06454699244278748, 6.4546995e-02) * e0_ + RFSEA_LIT(251.15486873645918, 2.5115486e+02) * e1_;
        kf->x[4] += RFSEA_LIT(245.54123586898143, 2.4554123e+02) * e0_ + RFSEA_LIT(1828486.529235495, 1.8284865e+06) * e1_;
    }
    return kf->x[4];
}

/* Propagate to k+1 with the input held over the sample. */
RFSEA_INLINE void rfsea_kf_predict(rfsea_kf_t *kf, rfsea_real tau_m)
{
    if (!RFSEA_FINITE(tau_m)) {
        kf->status |= RFSEA_STATUS_INPUT;
        tau_m = RFSEA_LIT(0.0, 0.0);
    }
    {
        const rfsea_real x0_ = (RFSEA_LIT(0.00037584897646245595, 3.7584896e-04) * kf->x[3] + RFSEA_LIT(3.0488059898231796e-06, 3.048806e-06) * kf->x[4]) + ((RFSEA_LIT(0.07654717025177606, 7.654717e-02) * tau_m + kf->x[0]) + (RFSEA_LIT(0.9466859200266204, 9.466859e-01) * kf->x[1] + RFSEA_LIT(0.0009953295327594332, 9.953296e-04) * kf->x[2]));
        const rfsea_real x1_ = (RFSEA_LIT(1.214034723754741e-11, 1.2140347e-11) * kf->x[2] + RFSEA_LIT(0.0009945616298787901, 9.945616e-04) * kf->x[3]) + (RFSEA_LIT(1.530380296629296e-08, 1.5303803e-08) * kf->x[4] + (-RFSEA_LIT(6.69745963938182e-06, 6.69746e-06) * tau_m + RFSEA_LIT(0.9977162719375967, 9.9771625e-01) * kf->x[1]));
        const rfsea_real x2_ = (RFSEA_LIT(0.9906736347264647, 9.9067366e-01) * kf->x[2] + RFSEA_LIT(1.0647987923333337, 1.0647988) * kf->x[3]) + (RFSEA_LIT(0.006093568103566889, 6.093568e-03) * kf->x[4] + (RFSEA_LIT(152.85323664721227, 1.5285324e+02) * tau_m + RFSEA_LIT(1889.604247883899, 1.8896042e+03) * kf->x[1]));
        const rfsea_real x3_ = (RFSEA_LIT(2.4195569443660226e-08, 2.419557e-08) * kf->x[2] + RFSEA_LIT(0.9883816185551386, 9.883816e-01) * kf->x[3]) + (RFSEA_LIT(3.054814581648685e-05, 3.0548144e-05) * kf->x[4] + (-RFSEA_LIT(0.01336826493020091, 1.3368265e-02) * tau_m - RFSEA_LIT(4.558571733783779, 4.558572) * kf->x[1]));
        const rfsea_real x4_ = kf->x[4];
        if (!(x0_ * x0_ <= RFSEA_LIT(317159826056829.56, 3.171598e+14) && x1_ * x1_ <= RFSEA_LIT(2444340801.1342106, 2.4443407e+09) && x2_ * x2_ <= RFSEA_LIT(1.763372187264916e+20, 1.7633721e+20) && x3_ * x3_ <= RFSEA_LIT(545461873677681.44, 5.454619e+14) && x4_ * x4_ <= RFSEA_LIT(2.2014901279283e+22, 2.20149e+22))) {
            /* restart at rest at the filtered samples C x[k|k] (the call reads them first) */
            const uint_least8_t status_ = kf->status | RFSEA_STATUS_STATE;
            rfsea_kf_init_from(kf, kf->x[0], kf->x[1]);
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
#define RFSEA_COLD_ static __attribute__((__noinline__, __cold__, __unused__))
#else
#define RFSEA_COLD_ RFSEA_INLINE
#endif

/* The fused step's slow path, when its one test fails: rejected samples, or
 * the same filter in two calls, which replace a non-finite input by 0 and
 * restart a state out of its bounds (a false alarm costs only time). */
RFSEA_COLD_ rfsea_real rfsea_kf_step_fault_(rfsea_kf_t *kf, rfsea_real tau_m, rfsea_real theta_m, rfsea_real x_s)
{
    rfsea_real estimate_;
    if (!(theta_m <= RFSEA_LIMIT_THETA_M && theta_m >= -RFSEA_LIMIT_THETA_M && x_s <= RFSEA_LIMIT_X_S && x_s >= -RFSEA_LIMIT_X_S)) {
        kf->status |= (RFSEA_FINITE(theta_m) && RFSEA_FINITE(x_s)) ? RFSEA_STATUS_RANGE : RFSEA_STATUS_MEASUREMENT;
        estimate_ = kf->x[4];
        rfsea_kf_predict(kf, tau_m);
        return estimate_;
    }
    estimate_ = rfsea_kf_update(kf, theta_m, x_s);
    rfsea_kf_predict(kf, tau_m);
    /* only a corrupted state gives an estimate out of its bound: the one at rest instead */
    if (!(estimate_ * estimate_ <= RFSEA_LIT(2.2014901279283e+22, 2.20149e+22))) {
        return kf->x[4];
    }
    return estimate_;
}

/* Update with y[k], then predict with u[k]; returns the estimate at k.
 * Fused: x[k+1|k] = Ad x + (Ad M) e + Bd u with e = y - C x. */
RFSEA_INLINE rfsea_real rfsea_kf_step(rfsea_kf_t *kf, rfsea_real tau_m, rfsea_real theta_m, rfsea_real x_s)
{
    rfsea_real estimate_;
    {
        const rfsea_real e0_ = theta_m - (kf->x[0]);
        const rfsea_real e1_ = x_s - (kf->x[1]);
        const rfsea_real x0_ = (RFSEA_LIT(4.492942800805514, 4.492943) * e1_ + (RFSEA_LIT(0.9466859200266204, 9.466859e-01) * kf->x[1] + RFSEA_LIT(0.0009953295327594332, 9.953296e-04) * kf->x[2])) + ((RFSEA_LIT(0.00037584897646245595, 3.7584896e-04) * kf->x[3] + RFSEA_LIT(3.0488059898231796e-06, 3.048806e-06) * kf->x[4]) + ((RFSEA_LIT(0.07654717025177606, 7.654717e-02) * tau_m + kf->x[0]) + RFSEA_LIT(2.0214691659726225, 2.021469) * e0_));
        const rfsea_real x1_ = (RFSEA_LIT(0.8598411368131285, 8.598411e-01) * e1_ + (-RFSEA_LIT(6.69745963938182e-06, 6.69746e-06) * tau_m + RFSEA_LIT(0.9977162719375967, 9.9771625e-01) * kf->x[1])) + ((RFSEA_LIT(1.214034723754741e-11, 1.2140347e-11) * kf->x[2] + RFSEA_LIT(0.0009945616298787901, 9.945616e-04) * kf->x[3]) + (RFSEA_LIT(1.530380296629296e-08, 1.5303803e-08) * kf->x[4] - RFSEA_LIT(8.67572850328161e-05, 8.675728e-05) * e0_));
        const rfsea_real x2_ = (RFSEA_LIT(12531.349907986863, 1.253135e+04) * e1_ + (RFSEA_LIT(152.85323664721227, 1.5285324e+02) * tau_m + RFSEA_LIT(1889.604247883899, 1.8896042e+03) * kf->x[1])) + ((RFSEA_LIT(0.9906736347264647, 9.9067366e-01) * kf->x[2] + RFSEA_LIT(1.0647987923333337, 1.0647988) * kf->x[3]) + (RFSEA_LIT(0.006093568103566889, 6.093568e-03) * kf->x[4] + RFSEA_LIT(1057.554569575543, 1.0575546e+03) * e0_));
        const rfsea_real x3_ = (RFSEA_LIT(301.4342508835922, 3.0143427e+02) * e1_ + (-RFSEA_LIT(0.01336826493020091, 1.3368265e-02) * tau_m - RFSEA_LIT(4.558571733783779, 4.558572) * kf->x[1])) + ((RFSEA_LIT(2.4195569443660226e-08, 2.419557e-08) * kf->x[2] + RFSEA_LIT(0.9883816185551386, 9.883816e-01) * kf->x[3]) + (RFSEA_LIT(3.054814581648685e-05, 3.0548144e-05) * kf->x[4] - RFSEA_LIT(0.05615012502549536, 5.6150123e-02) * e0_));
        const rfsea_real x4_ = RFSEA_LIT(1828486.529235495, 1.8284865e+06) * e1_ + (kf->x[4] + RFSEA_LIT(245.54123586898143, 2.4554123e+02) * e0_);
        /* one test on the fast path, after the step: every sample within its limit
         * and every new state within its bound (a non-finite input leaves NaN
         * in the new state); the slow path tests each on its own */
        const rfsea_real test_ = theta_m * RFSEA_LIT(2.6646233031126e+302, 5.043821e+32) + x_s * RFSEA_LIT(6.85765508599211e+304, 1.2980741e+35) + x0_ * RFSEA_LIT(1.0094306199127178e+301, 1.9107345e+31) + x1_ * RFSEA_LIT(3.6360904779175324e+303, 6.8826953e+33) + x2_ * RFSEA_LIT(1.3537658880042004e+298, 2.5625209e+28) + x3_ * RFSEA_LIT(7.697210434663065e+300, 1.4569922e+31) + x4_ * RFSEA_LIT(1.2115942086495755e+297, 2.2934065e+27);
        estimate_ = x4_;  /* a random walk predicts itself: x[k+1|k] = x[k|k] */
        if (!(RFSEA_FINITE(test_))) {
            return rfsea_kf_step_fault_(kf, tau_m, theta_m, x_s);
        }
        kf->x[0] = x0_;
        kf->x[1] = x1_;
        kf->x[2] = x2_;
        kf->x[3] = x3_;
        kf->x[4] = x4_;
    }
    return estimate_;
}

/* Kalman filter, runtime form: the same filter as rfsea_kf_step, with its
 * matrices read from a gains struct, so firmware can load gains designed for
 * other parameter values or another sample time without a rebuild
 * (`rfsea-gen gains TOPOLOGY --param NAME=VALUE --sample-time T` prints a
 * rfsea_kf_gains_t; rfsea_kf_default_gains is the design above). The
 * state is a rfsea_kf_t, with the same status flags:
 *   rfsea_kfg_init_from(&kf, &gains, theta_m, x_s);   (or rfsea_kfg_init(&kf))
 *   F_kf = rfsea_kfg_step(&kf, &gains, tau_m, theta_m, x_s);
 *   (rfsea_kfg_update then rfsea_kfg_predict is the same filter in two calls.)
 * The literal rfsea_kf_step is the faster: use it when the gains are fixed.
 * A struct from other parameter values is only as good as that design: the
 * same states, inputs and outputs, in the same order. */
typedef struct {
    rfsea_real Ad[5][5];  /* state transition (zero-order hold) */
    rfsea_real AM[5][2];  /* fused step's innovation gain, Ad M */
    rfsea_real Bd[5][1];  /* input matrix (zero-order hold) */
    rfsea_real C[2][5];  /* measurement matrix: the innovation e = y - C x */
    rfsea_real M[5][2];  /* update gain: x[k|k] = x[k|k-1] + M e */
    rfsea_real rest[5][2];  /* init_from: x[k|k-1] = rest y */
    rfsea_real limit[2];  /* sensor limits: a sample beyond is a fault */
    rfsea_real bound_square[5];  /* squared state bounds: a state beyond is a fault */
} rfsea_kf_gains_t;

/* The gains of rfsea_kf_step, the design of the topology file. */
static const rfsea_kf_gains_t rfsea_kf_default_gains = {
    {  /* Ad: state transition (zero-order hold) */
        {RFSEA_LIT(1.0, 1.0), RFSEA_LIT(0.9466859200266204, 9.466859e-01), RFSEA_LIT(0.0009953295327594332, 9.953296e-04), RFSEA_LIT(0.00037584897646245595, 3.7584896e-04), RFSEA_LIT(3.0488059898231796e-06, 3.048806e-06)},
        {RFSEA_LIT(0.0, 0.0), RFSEA_LIT(0.9977162719375967, 9.9771625e-01), RFSEA_LIT(1.214034723754741e-11, 1.2140347e-11), RFSEA_LIT(0.0009945616298787901, 9.945616e-04), RFSEA_LIT(1.530380296629296e-08, 1.5303803e-08)},
        {RFSEA_LIT(0.0, 0.0), RFSEA_LIT(1889.604247883899, 1.8896042e+03), RFSEA_LIT(0.9906736347264647, 9.9067366e-01), RFSEA_LIT(1.0647987923333337, 1.0647988), RFSEA_LIT(0.006093568103566889, 6.093568e-03)},
        {RFSEA_LIT(0.0, 0.0), RFSEA_LIT(-4.558571733783779, -4.558572), RFSEA_LIT(2.4195569443660226e-08, 2.419557e-08), RFSEA_LIT(0.9883816185551386, 9.883816e-01), RFSEA_LIT(3.054814581648685e-05, 3.0548144e-05)},
        {RFSEA_LIT(0.0, 0.0), RFSEA_LIT(0.0, 0.0), RFSEA_LIT(0.0, 0.0), RFSEA_LIT(0.0, 0.0), RFSEA_LIT(1.0, 1.0)}
    },
    {  /* AM: fused step's innovation gain, Ad M */
        {RFSEA_LIT(2.0214691659726225, 2.021469), RFSEA_LIT(4.492942800805514, 4.492943)},
        {RFSEA_LIT(-8.67572850328161e-05, -8.675728e-05), RFSEA_LIT(0.8598411368131285, 8.598411e-01)},
        {RFSEA_LIT(1057.554569575543, 1.0575546e+03), RFSEA_LIT(12531.349907986863, 1.253135e+04)},
        {RFSEA_LIT(-0.05615012502549536, -5.6150123e-02), RFSEA_LIT(301.4342508835922, 3.0143427e+02)},
        {RFSEA_LIT(245.54123586898143, 2.4554123e+02), RFSEA_LIT(1828486.529235495, 1.8284865e+06)}
    },
    {  /* Bd: input matrix (zero-order hold) */
        {RFSEA_LIT(0.07654717025177606, 7.654717e-02)},
        {RFSEA_LIT(-6.69745963938182e-06, -6.69746e-06)},
        {RFSEA_LIT(152.85323664721227, 1.5285324e+02)},
        {RFSEA_LIT(-0.01336826493020091, -1.3368265e-02)},
        {RFSEA_LIT(0.0, 0.0)}
    },
    {  /* C: measurement matrix: the innovation e = y - C x */
        {RFSEA_LIT(1.0, 1.0), RFSEA_LIT(0.0, 0.0), RFSEA_LIT(0.0, 0.0), RFSEA_LIT(0.0, 0.0), RFSEA_LIT(0.0, 0.0)},
        {RFSEA_LIT(0.0, 0.0), RFSEA_LIT(1.0, 1.0), RFSEA_LIT(0.0, 0.0), RFSEA_LIT(0.0, 0.0), RFSEA_LIT(0.0, 0.0)}
    },
    {  /* M: update gain: x[k|k] = x[k|k-1] + M e */
        {RFSEA_LIT(0.9596291097903333, 9.596291e-01), RFSEA_LIT(-1.748059081194406, -1.748059)},
        {RFSEA_LIT(-2.6392253515624157e-05, -2.6392254e-05), RFSEA_LIT(0.5834016741764813, 5.834017e-01)},
        {RFSEA_LIT(1066.1199720916354, 1.06612e+03), RFSEA_LIT(19.69875071464503, 1.9698751e+01)},
        {RFSEA_LIT(-0.06454699244278748, -6.4546995e-02), RFSEA_LIT(251.15486873645918, 2.5115486e+02)},
        {RFSEA_LIT(245.54123586898143, 2.4554123e+02), RFSEA_LIT(1828486.529235495, 1.8284865e+06)}
    },
    {  /* rest: init_from: x[k|k-1] = rest y */
        {RFSEA_LIT(1.0, 1.0), RFSEA_LIT(2.567899658751937, 2.5678997)},
        {RFSEA_LIT(0.0, 0.0), RFSEA_LIT(0.9996551654903024, 9.996552e-01)},
        {RFSEA_LIT(0.0, 0.0), RFSEA_LIT(3831.4923383482605, 3.8314924e+03)},
        {RFSEA_LIT(0.0, 0.0), RFSEA_LIT(-0.39482250077419, -3.948225e-01)},
        {RFSEA_LIT(0.0, 0.0), RFSEA_LIT(140898.47168579113, 1.4089847e+05)}
    },
    {RFSEA_LIT(674651.8852261009, 6.746519e+05), RFSEA_LIT(2621.44, 2.62144e+03)},  /* limit: sensor limits: a sample beyond is a fault */
    {RFSEA_LIT(317159826056829.56, 3.171598e+14), RFSEA_LIT(2444340801.1342106, 2.4443407e+09), RFSEA_LIT(1.763372187264916e+20, 1.7633721e+20), RFSEA_LIT(545461873677681.44, 5.454619e+14), RFSEA_LIT(2.2014901279283e+22, 2.20149e+22)}  /* bound_square: squared state bounds: a state beyond is a fault */
};

RFSEA_INLINE void rfsea_kfg_init(rfsea_kf_t *kf)
{
    rfsea_kf_init(kf);
}

/* every sample within its sensor limit (false for NaN too) */
RFSEA_INLINE int rfsea_kfg_within_(const rfsea_kf_gains_t *gains, const rfsea_real y_[2])
{
    int j_;
    for (j_ = 0; j_ < 2; ++j_) {
        if (!(y_[j_] <= gains->limit[j_] && y_[j_] >= -gains->limit[j_])) {
            return 0;
        }
    }
    return 1;
}

RFSEA_INLINE int rfsea_kfg_finite_(const rfsea_real y_[2])
{
    int j_;
    for (j_ = 0; j_ < 2; ++j_) {
        if (!RFSEA_FINITE(y_[j_])) {
            return 0;
        }
    }
    return 1;
}

/* flag samples that within_ refused: beyond a limit, or not finite */
RFSEA_INLINE void rfsea_kfg_reject_(rfsea_kf_t *kf, const rfsea_real y_[2])
{
    if (rfsea_kfg_finite_(y_) != 0) {
        kf->status |= RFSEA_STATUS_RANGE;
    } else {
        kf->status |= RFSEA_STATUS_MEASUREMENT;
    }
}

/* x = rest y at samples within their limits, else zero; the status is the caller's */
RFSEA_INLINE void rfsea_kfg_restart_(rfsea_kf_t *kf, const rfsea_kf_gains_t *gains, const rfsea_real y_[2])
{
    const int within_ = rfsea_kfg_within_(gains, y_);
    int i_, j_;
    for (i_ = 0; i_ < 5; ++i_) {
        rfsea_real x_ = RFSEA_LIT(0.0, 0.0);
        if (within_ != 0) {
            for (j_ = 0; j_ < 2; ++j_) {
                x_ += gains->rest[i_][j_] * y_[j_];
            }
        }
        kf->x[i_] = x_;
    }
}

/* Start at rest at the samples y, as rfsea_kf_init_from. */
RFSEA_INLINE void rfsea_kfg_init_from(rfsea_kf_t *kf, const rfsea_kf_gains_t *gains, rfsea_real theta_m, rfsea_real x_s)
{
    rfsea_real y_[2];
    y_[0] = theta_m;
    y_[1] = x_s;
    rfsea_kf_init(kf);
    if (rfsea_kfg_within_(gains, y_) == 0) {
        rfsea_kfg_reject_(kf, y_);   /* on the status 0 of init */
        return;
    }
    rfsea_kfg_restart_(kf, gains, y_);
}

/* the innovation e = y - C x */
RFSEA_INLINE void rfsea_kfg_innovation_(const rfsea_kf_t *kf, const rfsea_kf_gains_t *gains, const rfsea_real y_[2], rfsea_real e_[2])
{
    int i_, j_;
    for (j_ = 0; j_ < 2; ++j_) {
        rfsea_real c_ = RFSEA_LIT(0.0, 0.0);
        for (i_ = 0; i_ < 5; ++i_) {
            c_ += gains->C[j_][i_] * kf->x[i_];
        }
        e_[j_] = y_[j_] - c_;
    }
}

RFSEA_INLINE rfsea_real rfsea_kfg_update_(rfsea_kf_t *kf, const rfsea_kf_gains_t *gains, const rfsea_real y_[2])
{
    rfsea_real e_[2];
    int i_, j_;
    if (rfsea_kfg_within_(gains, y_) == 0) {
        rfsea_kfg_reject_(kf, y_);
        return kf->x[4];
    }
    rfsea_kfg_innovation_(kf, gains, y_, e_);
    for (i_ = 0; i_ < 5; ++i_) {
        for (j_ = 0; j_ < 2; ++j_) {
            kf->x[i_] += gains->M[i_][j_] * e_[j_];
        }
    }
    return kf->x[4];
}

RFSEA_INLINE void rfsea_kfg_predict_(rfsea_kf_t *kf, const rfsea_kf_gains_t *gains, const rfsea_real u_[1])
{
    rfsea_real x_[5];
    int i_, k_;
    rfsea_real v_[1];
    for (k_ = 0; k_ < 1; ++k_) {
        v_[k_] = u_[k_];
        if (!RFSEA_FINITE(v_[k_])) {
            kf->status |= RFSEA_STATUS_INPUT;
            v_[k_] = RFSEA_LIT(0.0, 0.0);
        }
    }
    for (i_ = 0; i_ < 5; ++i_) {
        rfsea_real s_ = RFSEA_LIT(0.0, 0.0);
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
            rfsea_real y_[2];
            int j_;
            for (j_ = 0; j_ < 2; ++j_) {
                y_[j_] = RFSEA_LIT(0.0, 0.0);
                for (k_ = 0; k_ < 5; ++k_) {
                    y_[j_] += gains->C[j_][k_] * kf->x[k_];
                }
            }
            rfsea_kfg_restart_(kf, gains, y_);
            kf->status |= RFSEA_STATUS_STATE;
            return;
        }
    }
    for (i_ = 0; i_ < 5; ++i_) {
        kf->x[i_] = x_[i_];
    }
}

/* Correct with the samples y[k], as rfsea_kf_update. */
RFSEA_INLINE rfsea_real rfsea_kfg_update(rfsea_kf_t *kf, const rfsea_kf_gains_t *gains, rfsea_real theta_m, rfsea_real x_s)
{
    rfsea_real y_[2];
    y_[0] = theta_m;
    y_[1] = x_s;
    return rfsea_kfg_update_(kf, gains, y_);
}

/* Propagate to k+1 with the input held over the sample, as rfsea_kf_predict. */
RFSEA_INLINE void rfsea_kfg_predict(rfsea_kf_t *kf, const rfsea_kf_gains_t *gains, rfsea_real tau_m)
{
    rfsea_real u_[1];
    u_[0] = tau_m;
    rfsea_kfg_predict_(kf, gains, u_);
}

/* The step's slow path, as rfsea_kf_step's: rejected samples, or update then predict. */
RFSEA_INLINE rfsea_real rfsea_kfg_step_fault_(rfsea_kf_t *kf, const rfsea_kf_gains_t *gains, const rfsea_real u_[1], const rfsea_real y_[2])
{
    rfsea_real estimate_;
    if (rfsea_kfg_within_(gains, y_) == 0) {
        rfsea_kfg_reject_(kf, y_);
        estimate_ = kf->x[4];
        rfsea_kfg_predict_(kf, gains, u_);
        return estimate_;
    }
    estimate_ = rfsea_kfg_update_(kf, gains, y_);
    rfsea_kfg_predict_(kf, gains, u_);
    /* only a corrupted state gives an estimate out of its bound: the one at rest instead */
    if (!(estimate_ * estimate_ <= gains->bound_square[4])) {
        return kf->x[4];
    }
    return estimate_;
}

/* Update with y[k], then predict with u[k]; returns the estimate of F_ext at k.
 * Fused: x[k+1|k] = Ad x + AM e + Bd u with e = y - C x, as rfsea_kf_step. */
RFSEA_INLINE rfsea_real rfsea_kfg_step(rfsea_kf_t *kf, const rfsea_kf_gains_t *gains, rfsea_real tau_m, rfsea_real theta_m, rfsea_real x_s)
{
    rfsea_real u_[1];
    rfsea_real y_[2], e_[2], x_[5], estimate_;
    int i_, j_, ok_;
    u_[0] = tau_m;
    y_[0] = theta_m;
    y_[1] = x_s;
    rfsea_kfg_innovation_(kf, gains, y_, e_);
    estimate_ = kf->x[4];
    for (j_ = 0; j_ < 2; ++j_) {
        estimate_ += gains->M[4][j_] * e_[j_];
    }
    ok_ = rfsea_kfg_within_(gains, y_);
    for (i_ = 0; i_ < 5; ++i_) {
        rfsea_real s_ = RFSEA_LIT(0.0, 0.0);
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
        return rfsea_kfg_step_fault_(kf, gains, u_, y_);
    }
    for (i_ = 0; i_ < 5; ++i_) {
        kf->x[i_] = x_[i_];
    }
    return estimate_;
}

/* External force observer: one Q filter per measured signal. */
typedef struct {
    rfsea_real xi[2][2];
    rfsea_real estimate[1];
    uint_least8_t status;
} rfsea_efo_t;

RFSEA_INLINE void rfsea_efo_init(rfsea_efo_t *efo)
{
    efo->xi[0][0] = RFSEA_LIT(0.0, 0.0);
    efo->xi[0][1] = RFSEA_LIT(0.0, 0.0);
    efo->xi[1][0] = RFSEA_LIT(0.0, 0.0);
    efo->xi[1][1] = RFSEA_LIT(0.0, 0.0);
    efo->estimate[0] = RFSEA_LIT(0.0, 0.0);
    efo->status = 0u;
}

/* Start at rest at the samples y: every Q filter at its constant signal, the
 * estimate the static one. Samples that are not finite or beyond their limits
 * start from zero, with the flag set. */
RFSEA_INLINE void rfsea_efo_init_from(rfsea_efo_t *efo, rfsea_real theta_m, rfsea_real x_s)
{
    rfsea_efo_init(efo);
    if (!(theta_m <= RFSEA_LIMIT_THETA_M && theta_m >= -RFSEA_LIMIT_THETA_M && x_s <= RFSEA_LIMIT_X_S && x_s >= -RFSEA_LIMIT_X_S)) {
        efo->status |= (RFSEA_FINITE(theta_m) && RFSEA_FINITE(x_s)) ? RFSEA_STATUS_RANGE : RFSEA_STATUS_MEASUREMENT;  /* init cleared it */
        return;
    }
    efo->xi[0][0] = RFSEA_LIT(0.9999999999999993, 1.0) * theta_m;
    efo->xi[1][0] = RFSEA_LIT(0.9999999999999993, 1.0) * x_s;
    efo->estimate[0] = RFSEA_LIT(141350.00000000035, 1.4135e+05) * x_s;
}/* The EFO step's slow path, when its one test fails: every sample and state
 * tested on its own; rejected samples, or a restart at rest at the samples
 * when a state left its bounds (a false alarm costs only time). */
RFSEA_COLD_ rfsea_real rfsea_efo_step_fault_(rfsea_efo_t *efo, rfsea_real theta_m, rfsea_real x_s)
{
    if (!(theta_m <= RFSEA_LIMIT_THETA_M && theta_m >= -RFSEA_LIMIT_THETA_M && x_s <= RFSEA_LIMIT_X_S && x_s >= -RFSEA_LIMIT_X_S)) {
        efo->status |= (RFSEA_FINITE(theta_m) && RFSEA_FINITE(x_s)) ? RFSEA_STATUS_RANGE : RFSEA_STATUS_MEASUREMENT;
        return efo->estimate[0];
    }
    {
        const rfsea_real estimate0_ = (-RFSEA_LIT(0.7643172786047991, 7.643173e-01) * efo->xi[0][1] + (RFSEA_LIT(59.68549028739562, 5.968549e+01) * theta_m - RFSEA_LIT(59.68549028739562, 5.968549e+01) * efo->xi[0][0])) + (-RFSEA_LIT(8662.988884830105, 8.662989e+03) * efo->xi[1][1] + (RFSEA_LIT(682693.0105567644, 6.82693e+05) * x_s - RFSEA_LIT(541343.0105567644, 5.41343e+05) * efo->xi[1][0]));
        const rfsea_real n0_0_ = RFSEA_LIT(0.0008596618120777663, 8.596618e-04) * efo->xi[0][1] + (RFSEA_LIT(0.010605652504914027, 1.0605653e-02) * theta_m + RFSEA_LIT(0.9893943474950859, 9.8939437e-01) * efo->xi[0][0]);
        const rfsea_real n0_1_ = RFSEA_LIT(0.7193236241555615, 7.1932364e-01) * efo->xi[0][1] + (RFSEA_LIT(21.211305009828294, 2.1211306e+01) * theta_m - RFSEA_LIT(21.211305009828294, 2.1211306e+01) * efo->xi[0][0]);
        const rfsea_real n1_0_ = RFSEA_LIT(0.0008596618120777663, 8.596618e-04) * efo->xi[1][1] + (RFSEA_LIT(0.010605652504914027, 1.0605653e-02) * x_s + RFSEA_LIT(0.9893943474950859, 9.8939437e-01) * efo->xi[1][0]);
        const rfsea_real n1_1_ = RFSEA_LIT(0.7193236241555615, 7.1932364e-01) * efo->xi[1][1] + (RFSEA_LIT(21.211305009828294, 2.1211306e+01) * x_s - RFSEA_LIT(21.211305009828294, 2.1211306e+01) * efo->xi[1][0]);
        if (!(n0_0_ * n0_0_ <= RFSEA_LIT(29129930639304.13, 2.912993e+13) && n0_1_ * n0_1_ <= RFSEA_LIT(3.9105751480082214e+17, 3.9105753e+17) && n1_0_ * n1_0_ <= RFSEA_LIT(439804651.1103953, 4.3980464e+08) && n1_1_ * n1_1_ <= RFSEA_LIT(5904199223496.068, 5.904199e+12))) {
            const uint_least8_t status_ = efo->status | RFSEA_STATUS_STATE;
            rfsea_efo_init_from(efo, theta_m, x_s);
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
RFSEA_INLINE rfsea_real rfsea_efo_step(rfsea_efo_t *efo, rfsea_real theta_m, rfsea_real x_s)
{
    {
        const rfsea_real estimate0_ = (-RFSEA_LIT(0.7643172786047991, 7.643173e-01) * efo->xi[0][1] + (RFSEA_LIT(59.68549028739562, 5.968549e+01) * theta_m - RFSEA_LIT(59.68549028739562, 5.968549e+01) * efo->xi[0][0])) + (-RFSEA_LIT(8662.988884830105, 8.662989e+03) * efo->xi[1][1] + (RFSEA_LIT(682693.0105567644, 6.82693e+05) * x_s - RFSEA_LIT(541343.0105567644, 5.41343e+05) * efo->xi[1][0]));
        const rfsea_real n0_0_ = RFSEA_LIT(0.0008596618120777663, 8.596618e-04) * efo->xi[0][1] + (RFSEA_LIT(0.010605652504914027, 1.0605653e-02) * theta_m + RFSEA_LIT(0.9893943474950859, 9.8939437e-01) * efo->xi[0][0]);
        const rfsea_real n0_1_ = RFSEA_LIT(0.7193236241555615, 7.1932364e-01) * efo->xi[0][1] + (RFSEA_LIT(21.211305009828294, 2.1211306e+01) * theta_m - RFSEA_LIT(21.211305009828294, 2.1211306e+01) * efo->xi[0][0]);
        const rfsea_real n1_0_ = RFSEA_LIT(0.0008596618120777663, 8.596618e-04) * efo->xi[1][1] + (RFSEA_LIT(0.010605652504914027, 1.0605653e-02) * x_s + RFSEA_LIT(0.9893943474950859, 9.8939437e-01) * efo->xi[1][0]);
        const rfsea_real n1_1_ = RFSEA_LIT(0.7193236241555615, 7.1932364e-01) * efo->xi[1][1] + (RFSEA_LIT(21.211305009828294, 2.1211306e+01) * x_s - RFSEA_LIT(21.211305009828294, 2.1211306e+01) * efo->xi[1][0]);
        /* one test on the fast path: every sample within its limit and every
         * new filter state within its bound; the slow path tests each on its own */
        const rfsea_real test_ = theta_m * RFSEA_LIT(2.6646233031126e+302, 5.043821e+32) + x_s * RFSEA_LIT(6.85765508599211e+304, 1.2980741e+35) + n0_0_ * RFSEA_LIT(3.3307791288907685e+301, 6.3047764e+31) + n0_1_ * RFSEA_LIT(2.8747179577546977e+299, 5.441506e+29) + n1_0_ * RFSEA_LIT(8.572068857490184e+303, 1.6225926e+34) + n1_1_ * RFSEA_LIT(7.398353155870566e+301, 1.400422e+32);
        if (!(RFSEA_FINITE(test_))) {
            return rfsea_efo_step_fault_(efo, theta_m, x_s);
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

#endif /* RFSEA_OBSERVER_H */
