/* rfsea_observer_q.h: generated from templates/observer_q.h.j2 by rfsea-gen 0.1.0.
 * Do not edit: change the topology file and run `rfsea-gen generate rfsea.toml`.
 *
 * Reaction-force-sensing SEA, unlumped model: the motor housing floats on the spring
 * Topology file rfsea.toml, sha256 f0958a210b20599b9a120104f4be327c18ca9563f4d510617f179059fd2b1e8d
 *
 * Integer-only Kalman filter: the steady-state filter of rfsea_observer.h
 * in 32-bit integers with 64-bit sums, for cores without an FPU (Cortex-M0,
 * M0+, M3). No float or double anywhere in a function; the _LSB macros are
 * documentation and conversion constants only.
 *
 * Use:
 *   #include "rfsea_observer_q.h"
 *   rfsea_kfq_t kf;   rfsea_kfq_init_from(&kf, theta_m, x_s);   (or rfsea_kfq_init(&kf): from zero)
 *   every sample, the inputs held over the period, then the measured counts:
 *     int32_t F = rfsea_kfq_step(&kf, tau_m, theta_m, x_s);
 *   F * RFSEA_Q_EST_LSB is the estimate of F_ext [N].
 *
 * Units (one count of each is worth its _LSB, in SI):
 *   input tau_m: RFSEA_Q_U_LSB_TAU_M = 2^-17 N*m; full scale 6435.508112765011,
 *     saturated at +-RFSEA_Q_U_MAX_TAU_M = 843514919 counts (RFSEA_Q_STATUS_INPUT);
 *   measured theta_m: raw sensor counts, RFSEA_Q_Y_LSB_THETA_M = 0.0003141592653589793 rad;
 *     accepted while |counts| <= RFSEA_Q_Y_MAX_THETA_M = 2097152 (2^21.0);
 *   measured x_s: raw sensor counts, RFSEA_Q_Y_LSB_X_S = 1.220703125e-06 m;
 *     accepted while |counts| <= RFSEA_Q_Y_MAX_X_S = 1048576 (2^20.0);
 *   estimate: RFSEA_Q_EST_LSB = 2^-12 N; saturated at +-RFSEA_Q_EST_MAX = 741081088
 *     (full scale 180928.0 N).
 *
 * State formats (Q formats of the SI unit: x = X * LSB), from the l1 bound of
 * the filter x+ = Phi x + Ad M y + Bd u (Phi = Ad (I - M C)) with the counts
 * at their limits and the inputs at full scale; each
 * state saturates at its bound (RFSEA_Q_STATUS_STATE):
 *   x[0] theta_m [rad]: LSB 2^-18, |X| <= 823494970 (3141.3840103149414 rad)
 *   x[1] x_s [m]: LSB 2^-28, |X| <= 871463709 (3.2464553005993366 m)
 *   x[2] theta_m_dot [rad/s]: LSB 2^-7, |X| <= 390114554 (3047769.953125 rad/s)
 *   x[3] x_s_dot [m/s]: LSB 2^-19, |X| <= 861632674 (1643.4339027404785 m/s)
 *   x[4] F_ext [N]: LSB 2^-12, |X| <= 741081088 (180928.0 N)
 * Innovations e = y - C x in theta_m counts / 64, x_s counts / 256.
 *
 * Arithmetic, and why nothing overflows: every signal v (state, innovation,
 * input) is 32-bit and bounded by its saturation below 2^31; it is split as
 * v = vh 65536 + vl (vh = v >> 16, 0 <= vl < 65536). A coefficient is its
 * sign and magnitude; one below 2^16 multiplies both halves (16 x 16 -> 32
 * bits: one MULS each on a Cortex-M0, c vl unsigned), a larger one (< 2^28)
 * is split too (c = ch 65536 + cl: four such products); every product fits
 * 32 bits. The products
 * are summed in three int64 accumulators, recombined exactly, rounded half
 * up ((sum + 2^(s-1)) >> s) and saturated. The generator bounds every
 * accumulator from the saturation limits and the coefficients: the largest
 * is 2^57.6, below 2^62, so no signed overflow can occur for any
 * arguments (rfsea_gen.fixed.check_bounds). 12 short and 22 long products a step.
 * Requires a compiler whose >> of a negative signed integer is arithmetic
 * (GCC, Clang, Arm Compiler, IAR: checked at compile time below).
 *
 * Faults (status flags, set until the next init or init_from; the same
 * values as the float header's):
 *   RFSEA_Q_STATUS_RANGE  a sample beyond its accepted counts: the correction is
 *                        skipped, the estimate is the prediction;
 *   RFSEA_Q_STATUS_INPUT  an input beyond its full scale: saturated;
 *   RFSEA_Q_STATUS_STATE  a state, innovation or the estimate saturated.
 * The result is always within +-RFSEA_Q_EST_MAX.
 *
 * Define RFSEA_Q_INLINE before the include for a compiler without C99 inline
 * (Keil ARMCC 5: __inline); it defaults to static inline. RFSEA_Q_WIDE_MULTIPLY
 * (below) chooses the products: the split ones (0, the default on a
 * Cortex-M0/M0+) or 32 x 32 -> 64 ones (1, the default on a Cortex-M3/M4/M7
 * and 64-bit hosts); both compute the same exact sums, so the same bits.
 */
#ifndef RFSEA_OBSERVER_Q_H
#define RFSEA_OBSERVER_Q_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#ifndef RFSEA_Q_INLINE
#if defined(__cplusplus) || (defined(__STDC_VERSION__) && __STDC_VERSION__ >= 199901L)
#define RFSEA_Q_INLINE static inline
#else
#define RFSEA_Q_INLINE static __inline
#endif
#endif

/* 1: products as (int64_t)c * v, for cores with a 32 x 32 -> 64 multiply
 * (Cortex-M3/M4/M7: SMLAL; 64-bit hosts); 0: the split 16 x 16 -> 32 products
 * for a Cortex-M0/M0+ (no call to __aeabi_lmul). Both give the same bits. */
#ifndef RFSEA_Q_WIDE_MULTIPLY
#if defined(__ARM_ARCH_7M__) || defined(__ARM_ARCH_7EM__) || defined(__ARM_ARCH_8M_MAIN__) \
    || defined(__x86_64__) || defined(__aarch64__) || defined(_M_X64)
#define RFSEA_Q_WIDE_MULTIPLY 1
#else
#define RFSEA_Q_WIDE_MULTIPLY 0
#endif
#endif

/* the split and the rounding need an arithmetic >> of negative integers */
typedef char rfsea_q_arithmetic_shift_[((-8) >> 1) == -4 ? 1 : -1];

#define RFSEA_Q_N_STATES 5
#define RFSEA_Q_STATUS_INPUT 2u
#define RFSEA_Q_STATUS_RANGE 4u
#define RFSEA_Q_STATUS_STATE 8u
#define RFSEA_Q_U_LSB_TAU_M 7.62939453125e-06  /* N*m per count */
#define RFSEA_Q_U_MAX_TAU_M INT32_C(843514919)
#define RFSEA_Q_Y_LSB_THETA_M 0.0003141592653589793  /* rad per count */
#define RFSEA_Q_Y_MAX_THETA_M INT32_C(2097152)
#define RFSEA_Q_Y_LSB_X_S 1.220703125e-06  /* m per count */
#define RFSEA_Q_Y_MAX_X_S INT32_C(1048576)
#define RFSEA_Q_EST_LSB 0.000244140625  /* N per count */
#define RFSEA_Q_EST_MAX INT32_C(741081088)
#define RFSEA_Q_X_LSB_THETA_M 3.814697265625e-06  /* rad per count */
#define RFSEA_Q_X_LSB_X_S 3.725290298461914e-09  /* m per count */
#define RFSEA_Q_X_LSB_THETA_M_DOT 0.0078125  /* rad/s per count */
#define RFSEA_Q_X_LSB_X_S_DOT 1.9073486328125e-06  /* m/s per count */
#define RFSEA_Q_X_LSB_F_EXT 0.000244140625  /* N per count */

/* Between calls x holds x[k|k-1], each state in its LSB. */
typedef struct {
    int32_t x[5];
    unsigned int status;
} rfsea_kfq_t;

/* v saturated at +-limit (limit > 0), with flag set in *status when it was beyond */
RFSEA_Q_INLINE int32_t rfsea_q_sat_(int64_t v, int32_t limit, unsigned int *status,
                                 unsigned int flag)
{
    if (v > limit) {
        *status |= flag;
        return limit;
    }
    if (v < -limit) {
        *status |= flag;
        return -limit;
    }
    return (int32_t)v;
}

RFSEA_Q_INLINE void rfsea_kfq_init(rfsea_kfq_t *kf)
{
    kf->x[0] = 0;
    kf->x[1] = 0;
    kf->x[2] = 0;
    kf->x[3] = 0;
    kf->x[4] = 0;
    kf->status = 0u;
}

/* Start at rest at the counts y: x[k|k-1] is the filter's fixed point for
 * constant y and zero input (as the float header's init_from). Counts beyond
 * their limits start from zero, with the range flag set. */
RFSEA_Q_INLINE void rfsea_kfq_init_from(rfsea_kfq_t *kf, int32_t theta_m, int32_t x_s)
{
    unsigned int unused_ = 0u;  /* the rest is within the bounds by construction */
    rfsea_kfq_init(kf);
    if (!(theta_m <= RFSEA_Q_Y_MAX_THETA_M && theta_m >= -RFSEA_Q_Y_MAX_THETA_M && x_s <= RFSEA_Q_Y_MAX_X_S && x_s >= -RFSEA_Q_Y_MAX_X_S)) {
        kf->status = RFSEA_Q_STATUS_RANGE;
        return;
    }
    kf->x[0] = rfsea_q_sat_(((int64_t)1349304 * theta_m + (int64_t)13463 * x_s + INT64_C(8192)) >> 14,
                           INT32_C(823494970), &unused_, RFSEA_Q_STATUS_STATE);
    kf->x[1] = rfsea_q_sat_(((int64_t)10482 * x_s + INT64_C(16)) >> 5,
                           INT32_C(871463709), &unused_, RFSEA_Q_STATUS_STATE);
    kf->x[2] = rfsea_q_sat_(((int64_t)9809 * x_s + INT64_C(8192)) >> 14,
                           INT32_C(390114554), &unused_, RFSEA_Q_STATUS_STATE);
    kf->x[3] = rfsea_q_sat_(((int64_t)-8280 * x_s + INT64_C(16384)) >> 15,
                           INT32_C(861632674), &unused_, RFSEA_Q_STATUS_STATE);
    kf->x[4] = rfsea_q_sat_(((int64_t)11272 * x_s + INT64_C(8)) >> 4,
                           INT32_C(741081088), &unused_, RFSEA_Q_STATUS_STATE);
    (void)unused_;
}

/* Update with the counts y[k], then predict with the inputs u[k]; returns the
 * estimate of F_ext at k in RFSEA_Q_EST_LSB.
 * Fused: x[k+1|k] = x + (Ad - I) x + (Ad M) e + Bd u with e = y - C x. */
RFSEA_Q_INLINE int32_t rfsea_kfq_step(rfsea_kfq_t *kf, int32_t tau_m, int32_t theta_m, int32_t x_s)
{
    const int32_t u0_ = rfsea_q_sat_(tau_m, RFSEA_Q_U_MAX_TAU_M, &kf->status, RFSEA_Q_STATUS_INPUT);
    int32_t e0_ = 0;
    int32_t e1_ = 0;
    int64_t d0_;
    int64_t d1_;
    int64_t d2_;
    int64_t d3_;
    int64_t d4_;
    const int32_t x0_ = kf->x[0];
    const int32_t x1_ = kf->x[1];
    const int32_t x2_ = kf->x[2];
    const int32_t x3_ = kf->x[3];
    const int32_t x4_ = kf->x[4];
#if !RFSEA_Q_WIDE_MULTIPLY
    const int32_t x0_h_ = x0_ >> 16;
    const int32_t x0_l_ = x0_ & 0xFFFF;
    const int32_t x1_h_ = x1_ >> 16;
    const int32_t x1_l_ = x1_ & 0xFFFF;
    const int32_t x2_h_ = x2_ >> 16;
    const int32_t x2_l_ = x2_ & 0xFFFF;
    const int32_t x3_h_ = x3_ >> 16;
    const int32_t x3_l_ = x3_ & 0xFFFF;
    const int32_t x4_h_ = x4_ >> 16;
    const int32_t x4_l_ = x4_ & 0xFFFF;
#endif
    if (theta_m <= RFSEA_Q_Y_MAX_THETA_M && theta_m >= -RFSEA_Q_Y_MAX_THETA_M && x_s <= RFSEA_Q_Y_MAX_X_S && x_s >= -RFSEA_Q_Y_MAX_X_S) {
        int64_t cx_;
        {
#if RFSEA_Q_WIDE_MULTIPLY
            int64_t acc_ = INT64_C(8192);
            acc_ += (int64_t)12732 * x0_;
            cx_ = acc_ >> 14;
#else
            int64_t mid_ = 0, low_ = 0;
            mid_ += (int32_t)12732 * x0_h_;
            low_ += 12732u * (uint32_t)x0_l_;
            cx_ = (mid_ * INT64_C(65536) + low_ + INT64_C(8192)) >> 14;
#endif
        }
        e0_ = rfsea_q_sat_((int64_t)theta_m * INT64_C(64) - cx_, INT32_C(774175224), &kf->status, RFSEA_Q_STATUS_STATE);
        {
#if RFSEA_Q_WIDE_MULTIPLY
            int64_t acc_ = INT64_C(8192);
            acc_ += (int64_t)12800 * x1_;
            cx_ = acc_ >> 14;
#else
            int64_t mid_ = 0, low_ = 0;
            mid_ += (int32_t)12800 * x1_h_;
            low_ += 12800u * (uint32_t)x1_l_;
            cx_ = (mid_ * INT64_C(65536) + low_ + INT64_C(8192)) >> 14;
#endif
        }
        e1_ = rfsea_q_sat_((int64_t)x_s * INT64_C(256) - cx_, INT32_C(949266479), &kf->status, RFSEA_Q_STATUS_STATE);
    } else {
        kf->status |= RFSEA_Q_STATUS_RANGE;   /* prediction only */
    }
    {
#if !RFSEA_Q_WIDE_MULTIPLY
        const int32_t e0_h_ = e0_ >> 16;
        const int32_t e0_l_ = e0_ & 0xFFFF;
        const int32_t e1_h_ = e1_ >> 16;
        const int32_t e1_l_ = e1_ & 0xFFFF;
        const int32_t u0_h_ = u0_ >> 16;
        const int32_t u0_l_ = u0_ & 0xFFFF;
#endif
        {
#if RFSEA_Q_WIDE_MULTIPLY
            int64_t acc_ = INT64_C(33554432);
            acc_ += (int64_t)174564862 * e0_;
            acc_ += (int64_t)376895 * e1_;
            acc_ += (int64_t)10273987 * u0_;
            acc_ += (int64_t)62042 * x1_;
            acc_ += (int64_t)136797049 * x2_;
            acc_ += (int64_t)12611 * x3_;
            acc_ += (int64_t)13095 * x4_;
            d0_ = acc_ >> 26;
#else
            int64_t mid_ = 0, low_ = 0;
            int32_t hh_ = 0;
            int32_t hl_ = 0;
            hh_ += (int32_t)2663 * e0_h_;
            hh_ += (int32_t)5 * e1_h_;
            hh_ += (int32_t)156 * u0_h_;
            hh_ += (int32_t)2087 * x2_h_;
            hl_ += (int32_t)2663 * e0_l_;
            hl_ += (int32_t)5 * e1_l_;
            hl_ += (int32_t)156 * u0_l_;
            hl_ += (int32_t)2087 * x2_l_;
            mid_ += (int32_t)42494 * e0_h_;
            mid_ += (int32_t)49215 * e1_h_;
            mid_ += (int32_t)50371 * u0_h_;
            mid_ += (int32_t)62042 * x1_h_;
            mid_ += (int32_t)23417 * x2_h_;
            mid_ += (int32_t)12611 * x3_h_;
            mid_ += (int32_t)13095 * x4_h_;
            low_ += 42494u * (uint32_t)e0_l_;
            low_ += 49215u * (uint32_t)e1_l_;
            low_ += 50371u * (uint32_t)u0_l_;
            low_ += 62042u * (uint32_t)x1_l_;
            low_ += 23417u * (uint32_t)x2_l_;
            low_ += 12611u * (uint32_t)x3_l_;
            low_ += 13095u * (uint32_t)x4_l_;
            d0_ = ((int64_t)hh_ * INT64_C(4294967296) + ((int64_t)hl_ + mid_) * INT64_C(65536) + low_ + INT64_C(33554432)) >> 26;
#endif
        }
        {
#if RFSEA_Q_WIDE_MULTIPLY
            int64_t acc_ = INT64_C(67108864);
            acc_ += (int64_t)-15343542 * e0_;
            acc_ += (int64_t)147719582 * e1_;
            acc_ += (int64_t)-1840984 * u0_;
            acc_ += (int64_t)-306517 * x1_;
            acc_ += (int64_t)3417 * x2_;
            acc_ += (int64_t)68345755 * x3_;
            acc_ += (int64_t)134614 * x4_;
            d1_ = acc_ >> 27;
#else
            int64_t mid_ = 0, low_ = 0;
            int32_t hh_ = 0;
            int32_t hl_ = 0;
            hh_ -= (int32_t)234 * e0_h_;
            hh_ += (int32_t)2254 * e1_h_;
            hh_ -= (int32_t)28 * u0_h_;
            hh_ -= (int32_t)4 * x1_h_;
            hh_ += (int32_t)1042 * x3_h_;
            hh_ += (int32_t)2 * x4_h_;
            hl_ -= (int32_t)234 * e0_l_;
            hl_ += (int32_t)2254 * e1_l_;
            hl_ -= (int32_t)28 * u0_l_;
            hl_ -= (int32_t)4 * x1_l_;
            hl_ += (int32_t)1042 * x3_l_;
            hl_ += (int32_t)2 * x4_l_;
            mid_ -= (int32_t)8118 * e0_h_;
            mid_ += (int32_t)1438 * e1_h_;
            mid_ -= (int32_t)5976 * u0_h_;
            mid_ -= (int32_t)44373 * x1_h_;
            mid_ += (int32_t)3417 * x2_h_;
            mid_ += (int32_t)57243 * x3_h_;
            mid_ += (int32_t)3542 * x4_h_;
            low_ -= 8118u * (uint32_t)e0_l_;
            low_ += 1438u * (uint32_t)e1_l_;
            low_ -= 5976u * (uint32_t)u0_l_;
            low_ -= 44373u * (uint32_t)x1_l_;
            low_ += 3417u * (uint32_t)x2_l_;
            low_ += 57243u * (uint32_t)x3_l_;
            low_ += 3542u * (uint32_t)x4_l_;
            d1_ = ((int64_t)hh_ * INT64_C(4294967296) + ((int64_t)hl_ + mid_) * INT64_C(65536) + low_ + INT64_C(67108864)) >> 27;
#endif
        }
        {
#if RFSEA_Q_WIDE_MULTIPLY
            int64_t acc_ = INT64_C(33554432);
            acc_ += (int64_t)44592574 * e0_;
            acc_ += (int64_t)513284 * e1_;
            acc_ += (int64_t)10017390 * u0_;
            acc_ += (int64_t)60467 * x1_;
            acc_ += (int64_t)-625882 * x2_;
            acc_ += (int64_t)17446 * x3_;
            acc_ += (int64_t)12779 * x4_;
            d2_ = acc_ >> 26;
#else
            int64_t mid_ = 0, low_ = 0;
            int32_t hh_ = 0;
            int32_t hl_ = 0;
            hh_ += (int32_t)680 * e0_h_;
            hh_ += (int32_t)7 * e1_h_;
            hh_ += (int32_t)152 * u0_h_;
            hh_ -= (int32_t)9 * x2_h_;
            hl_ += (int32_t)680 * e0_l_;
            hl_ += (int32_t)7 * e1_l_;
            hl_ += (int32_t)152 * u0_l_;
            hl_ -= (int32_t)9 * x2_l_;
            mid_ += (int32_t)28094 * e0_h_;
            mid_ += (int32_t)54532 * e1_h_;
            mid_ += (int32_t)55918 * u0_h_;
            mid_ += (int32_t)60467 * x1_h_;
            mid_ -= (int32_t)36058 * x2_h_;
            mid_ += (int32_t)17446 * x3_h_;
            mid_ += (int32_t)12779 * x4_h_;
            low_ += 28094u * (uint32_t)e0_l_;
            low_ += 54532u * (uint32_t)e1_l_;
            low_ += 55918u * (uint32_t)u0_l_;
            low_ += 60467u * (uint32_t)x1_l_;
            low_ -= 36058u * (uint32_t)x2_l_;
            low_ += 17446u * (uint32_t)x3_l_;
            low_ += 12779u * (uint32_t)x4_l_;
            d2_ = ((int64_t)hh_ * INT64_C(4294967296) + ((int64_t)hl_ + mid_) * INT64_C(65536) + low_ + INT64_C(33554432)) >> 26;
#endif
        }
        {
#if RFSEA_Q_WIDE_MULTIPLY
            int64_t acc_ = INT64_C(67108864);
            acc_ += (int64_t)-19395475 * e0_;
            acc_ += (int64_t)101144551 * e1_;
            acc_ += (int64_t)-7177033 * u0_;
            acc_ += (int64_t)-1195002 * x1_;
            acc_ += (int64_t)13302 * x2_;
            acc_ += (int64_t)-1559393 * x3_;
            acc_ += (int64_t)524813 * x4_;
            d3_ = acc_ >> 27;
#else
            int64_t mid_ = 0, low_ = 0;
            int32_t hh_ = 0;
            int32_t hl_ = 0;
            hh_ -= (int32_t)295 * e0_h_;
            hh_ += (int32_t)1543 * e1_h_;
            hh_ -= (int32_t)109 * u0_h_;
            hh_ -= (int32_t)18 * x1_h_;
            hh_ -= (int32_t)23 * x3_h_;
            hh_ += (int32_t)8 * x4_h_;
            hl_ -= (int32_t)295 * e0_l_;
            hl_ += (int32_t)1543 * e1_l_;
            hl_ -= (int32_t)109 * u0_l_;
            hl_ -= (int32_t)18 * x1_l_;
            hl_ -= (int32_t)23 * x3_l_;
            hl_ += (int32_t)8 * x4_l_;
            mid_ -= (int32_t)62355 * e0_h_;
            mid_ += (int32_t)22503 * e1_h_;
            mid_ -= (int32_t)33609 * u0_h_;
            mid_ -= (int32_t)15354 * x1_h_;
            mid_ += (int32_t)13302 * x2_h_;
            mid_ -= (int32_t)52065 * x3_h_;
            mid_ += (int32_t)525 * x4_h_;
            low_ -= 62355u * (uint32_t)e0_l_;
            low_ += 22503u * (uint32_t)e1_l_;
            low_ -= 33609u * (uint32_t)u0_l_;
            low_ -= 15354u * (uint32_t)x1_l_;
            low_ += 13302u * (uint32_t)x2_l_;
            low_ -= 52065u * (uint32_t)x3_l_;
            low_ += 525u * (uint32_t)x4_l_;
            d3_ = ((int64_t)hh_ * INT64_C(4294967296) + ((int64_t)hl_ + mid_) * INT64_C(65536) + low_ + INT64_C(67108864)) >> 27;
#endif
        }
        {
#if RFSEA_Q_WIDE_MULTIPLY
            int64_t acc_ = INT64_C(1024);
            acc_ += (int64_t)10111 * e0_;
            acc_ += (int64_t)73139 * e1_;
            d4_ = acc_ >> 11;
#else
            int64_t mid_ = 0, low_ = 0;
            int32_t hh_ = 0;
            int32_t hl_ = 0;
            hh_ += (int32_t)1 * e1_h_;
            hl_ += (int32_t)1 * e1_l_;
            mid_ += (int32_t)10111 * e0_h_;
            mid_ += (int32_t)7603 * e1_h_;
            low_ += 10111u * (uint32_t)e0_l_;
            low_ += 7603u * (uint32_t)e1_l_;
            d4_ = ((int64_t)hh_ * INT64_C(4294967296) + ((int64_t)hl_ + mid_) * INT64_C(65536) + low_ + INT64_C(1024)) >> 11;
#endif
        }
    }
    kf->x[0] = rfsea_q_sat_((int64_t)kf->x[0] + d0_, INT32_C(823494970), &kf->status, RFSEA_Q_STATUS_STATE);
    kf->x[1] = rfsea_q_sat_((int64_t)kf->x[1] + d1_, INT32_C(871463709), &kf->status, RFSEA_Q_STATUS_STATE);
    kf->x[2] = rfsea_q_sat_((int64_t)kf->x[2] + d2_, INT32_C(390114554), &kf->status, RFSEA_Q_STATUS_STATE);
    kf->x[3] = rfsea_q_sat_((int64_t)kf->x[3] + d3_, INT32_C(861632674), &kf->status, RFSEA_Q_STATUS_STATE);
    kf->x[4] = rfsea_q_sat_((int64_t)kf->x[4] + d4_, INT32_C(741081088), &kf->status, RFSEA_Q_STATUS_STATE);
    return kf->x[4];  /* a random walk predicts itself: x[k+1|k] = x[k|k] */
}

#ifdef __cplusplus
}
#endif

#endif /* RFSEA_OBSERVER_Q_H */
