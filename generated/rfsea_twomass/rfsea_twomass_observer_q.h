/* rfsea_twomass_observer_q.h: generated from templates/observer_q.h.j2 by rfsea-gen 0.1.0.
 * Do not edit: change the topology file and run `rfsea-gen generate rfsea_twomass.toml`.
 *
 * Reaction-force-sensing SEA, two-mass model: massless housing on the spring
 * Topology file rfsea_twomass.toml, sha256 7e38efeab32c9c9051675510fea6a438d3b98d4aa3a7fb6654d65641eb589591
 *
 * Integer-only Kalman filter: the steady-state filter of rfsea_twomass_observer.h
 * in 32-bit integers with 64-bit sums, for cores without an FPU (Cortex-M0,
 * M0+, M3). No float or double anywhere in a function; the _LSB macros are
 * documentation and conversion constants only.
 *
 * Use:
 *   #include "rfsea_twomass_observer_q.h"
 *   rfsea_twomass_kfq_t kf;   rfsea_twomass_kfq_init_from(&kf, theta_m, x_s);   (or rfsea_twomass_kfq_init(&kf): from zero)
 *   every sample, the inputs held over the period, then the measured counts:
 *     int32_t F = rfsea_twomass_kfq_step(&kf, tau_m, theta_m, x_s);
 *   F * RFSEA_TWOMASS_Q_EST_LSB is the estimate of F_ext [N].
 *
 * Units (one count of each is worth its _LSB, in SI):
 *   input tau_m: RFSEA_TWOMASS_Q_U_LSB_TAU_M = 2^-17 N*m; full scale 6337.759455120527,
 *     saturated at +-RFSEA_TWOMASS_Q_U_MAX_TAU_M = 830702807 counts (RFSEA_TWOMASS_Q_STATUS_INPUT);
 *   measured theta_m: raw sensor counts, RFSEA_TWOMASS_Q_Y_LSB_THETA_M = 0.0003141592653589793 rad;
 *     accepted while |counts| <= RFSEA_TWOMASS_Q_Y_MAX_THETA_M = 2097152 (2^21.0);
 *   measured x_s: raw sensor counts, RFSEA_TWOMASS_Q_Y_LSB_X_S = 1.220703125e-06 m;
 *     accepted while |counts| <= RFSEA_TWOMASS_Q_Y_MAX_X_S = 1048576 (2^20.0);
 *   estimate: RFSEA_TWOMASS_Q_EST_LSB = 2^-12 N; saturated at +-RFSEA_TWOMASS_Q_EST_MAX = 741081088
 *     (full scale 180928.0 N).
 *
 * State formats (Q formats of the SI unit: x = X * LSB), from the l1 bound of
 * the filter x+ = Phi x + Ad M y + Bd u (Phi = Ad (I - M C)) with the counts
 * at their limits and the inputs at full scale; each
 * state saturates at its bound (RFSEA_TWOMASS_Q_STATUS_STATE):
 *   x[0] theta_m [rad]: LSB 2^-18, |X| <= 820158871 (3128.657802581787 rad)
 *   x[1] x_s [m]: LSB 2^-28, |X| <= 896005299 (3.3378798477351665 m)
 *   x[2] theta_m_dot [rad/s]: LSB 2^-7, |X| <= 383111352 (2993057.4375 rad/s)
 *   x[3] x_s_dot [m/s]: LSB 2^-19, |X| <= 912583209 (1740.614336013794 m/s)
 *   x[4] F_ext [N]: LSB 2^-12, |X| <= 741081088 (180928.0 N)
 * Innovations e = y - C x in theta_m counts / 64, x_s counts / 256.
 *
 * Arithmetic, and why nothing overflows: every signal v (state, innovation,
 * input) is 32-bit and bounded by its saturation below 2^31; it is split as
 * v = vh 65536 + vl (vh = v >> 16, 0 <= vl < 65536). Each term of a row is
 * floor(m v / 2^k): a coefficient magnitude m < 2^16 with a shift k of its own
 * (so each keeps 16 significant bits) and the sign as += or -=, formed
 * from m vh and m vl (16 x 16 -> 32 bits: one MULS each on a Cortex-M0,
 * m vl unsigned); a term with k >= 32 is floor(m vh / 2^(k-16)) (one
 * product). The terms are summed 6 guard bits below the output LSB, rounded
 * half up ((sum + 2^(s-1)) >> s) and saturated. The generator bounds every
 * partial product and accumulator from the saturation limits and the
 * coefficients: 2 accumulators are provably within int32 and are int32,
 * 6 are int64 (the largest is 2^41.2, below 2^62), so no signed
 * overflow can occur for any arguments (rfsea_gen.fixed.check_bounds). An
 * int64 row sums its products in int32 partials where their bounds allow
 * (one per shift, added once as two words) and folds the old state in:
 * 23 int64 additions, 33 two-product and 1 one-product terms a step.
 * Requires a compiler whose >> of a negative signed integer is arithmetic
 * (GCC, Clang, Arm Compiler, IAR: checked at compile time below).
 *
 * Faults (status flags, set until the next init or init_from; the same
 * values as the float header's):
 *   RFSEA_TWOMASS_Q_STATUS_RANGE  a sample beyond its accepted counts: the correction is
 *                        skipped, the estimate is the prediction;
 *   RFSEA_TWOMASS_Q_STATUS_INPUT  an input beyond its full scale: saturated;
 *   RFSEA_TWOMASS_Q_STATUS_STATE  a state, innovation or the estimate saturated.
 * The result is always within +-RFSEA_TWOMASS_Q_EST_MAX.
 *
 * Define RFSEA_TWOMASS_Q_INLINE before the include for a compiler without C99 inline
 * (Keil ARMCC 5: __inline); it defaults to static inline. RFSEA_TWOMASS_Q_WIDE_MULTIPLY
 * (below) chooses the products: the split ones (0, the default on a
 * Cortex-M0/M0+) or 32 x 32 -> 64 ones (1, the default on a Cortex-M3/M4/M7
 * and 64-bit hosts); both compute the same exact sums, so the same bits.
 * The status word is uint_least8_t, the flags u-suffixed constants that fit it.
 * Builds as C90 too (with __inline), given a 64-bit integer type (long long
 * as an extension on a 32-bit target, as Keil ARMCC 5 has).
 *
 * MISRA C:2012 (cppcheck's misra addon, this header alone, both product
 * forms): no mandatory finding; advisory ones remain, among them 12.1
 * operator precedence, 15.5 several returns, 2.5 unused macros, 2.3 the
 * unused typedef that checks >>.
 * MISRA C:2012 deviations, all in the exact integer arithmetic:
 *   Rule 10.1 (required): >> of signed values, in the 16-bit split, the
 *     floored products and the rounding shift: they need an arithmetic shift
 *     (a floor division by a power of two), which the typedef below checks
 *     at compile time.
 *   Rule 10.4 (required), Rule 10.7 (required), Rule 10.8 (required): a 16 x
 *     16 bit product is formed in 32 bits (the low half's unsigned: both of
 *     its factors are below 2^16) and then widened or summed into a wider
 *     accumulator. Forming it in 64 bits would call __aeabi_lmul on a
 *     Cortex-M0; widening it after is exact, since every product fits 32 bits
 *     and every sum its accumulator (the bounds above).
 */
#ifndef RFSEA_TWOMASS_OBSERVER_Q_H
#define RFSEA_TWOMASS_OBSERVER_Q_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#ifndef RFSEA_TWOMASS_Q_INLINE
#if defined(__cplusplus) || (defined(__STDC_VERSION__) && __STDC_VERSION__ >= 199901L)
#define RFSEA_TWOMASS_Q_INLINE static inline
#else
#define RFSEA_TWOMASS_Q_INLINE static __inline
#endif
#endif

/* 1: products as (int64_t)c * v, for cores with a 32 x 32 -> 64 multiply
 * (Cortex-M3/M4/M7: SMLAL; 64-bit hosts); 0: the split 16 x 16 -> 32 products
 * for a Cortex-M0/M0+ (no call to __aeabi_lmul). Both give the same bits. */
#ifndef RFSEA_TWOMASS_Q_WIDE_MULTIPLY
#if defined(__ARM_ARCH_7M__) || defined(__ARM_ARCH_7EM__) || defined(__ARM_ARCH_8M_MAIN__) \
    || defined(__x86_64__) || defined(__aarch64__) || defined(_M_X64)
#define RFSEA_TWOMASS_Q_WIDE_MULTIPLY 1
#else
#define RFSEA_TWOMASS_Q_WIDE_MULTIPLY 0
#endif
#endif

/* the split and the rounding need an arithmetic >> of negative integers */
typedef char rfsea_twomass_q_arithmetic_shift_[((-8) >> 1) == -4 ? 1 : -1];

#define RFSEA_TWOMASS_Q_N_STATES 5
#define RFSEA_TWOMASS_Q_STATUS_INPUT 2u
#define RFSEA_TWOMASS_Q_STATUS_RANGE 4u
#define RFSEA_TWOMASS_Q_STATUS_STATE 8u
#define RFSEA_TWOMASS_Q_U_LSB_TAU_M 7.62939453125e-06  /* N*m per count */
#define RFSEA_TWOMASS_Q_U_MAX_TAU_M INT32_C(830702807)
#define RFSEA_TWOMASS_Q_Y_LSB_THETA_M 0.0003141592653589793  /* rad per count */
#define RFSEA_TWOMASS_Q_Y_MAX_THETA_M INT32_C(2097152)
#define RFSEA_TWOMASS_Q_Y_LSB_X_S 1.220703125e-06  /* m per count */
#define RFSEA_TWOMASS_Q_Y_MAX_X_S INT32_C(1048576)
#define RFSEA_TWOMASS_Q_EST_LSB 0.000244140625  /* N per count */
#define RFSEA_TWOMASS_Q_EST_MAX INT32_C(741081088)
#define RFSEA_TWOMASS_Q_X_LSB_THETA_M 3.814697265625e-06  /* rad per count */
#define RFSEA_TWOMASS_Q_X_LSB_X_S 3.725290298461914e-09  /* m per count */
#define RFSEA_TWOMASS_Q_X_LSB_THETA_M_DOT 0.0078125  /* rad/s per count */
#define RFSEA_TWOMASS_Q_X_LSB_X_S_DOT 1.9073486328125e-06  /* m/s per count */
#define RFSEA_TWOMASS_Q_X_LSB_F_EXT 0.000244140625  /* N per count */

/* Between calls x holds x[k|k-1], each state in its LSB. */
typedef struct {
    int32_t x[5];
    uint_least8_t status;
} rfsea_twomass_kfq_t;

/* v saturated at +-limit (limit > 0), with flag set in *status when it was beyond */
RFSEA_TWOMASS_Q_INLINE int32_t rfsea_twomass_q_sat_(int64_t v, int32_t limit, uint_least8_t *status,
                                 uint_least8_t flag)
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

RFSEA_TWOMASS_Q_INLINE void rfsea_twomass_kfq_init(rfsea_twomass_kfq_t *kf)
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
RFSEA_TWOMASS_Q_INLINE void rfsea_twomass_kfq_init_from(rfsea_twomass_kfq_t *kf, int32_t theta_m, int32_t x_s)
{
    uint_least8_t unused_ = 0u;  /* the rest is within the bounds by construction */
    rfsea_twomass_kfq_init(kf);
    if (!(theta_m <= RFSEA_TWOMASS_Q_Y_MAX_THETA_M && theta_m >= -RFSEA_TWOMASS_Q_Y_MAX_THETA_M && x_s <= RFSEA_TWOMASS_Q_Y_MAX_X_S && x_s >= -RFSEA_TWOMASS_Q_Y_MAX_X_S)) {
        kf->status = RFSEA_TWOMASS_Q_STATUS_RANGE;
        return;
    }
    kf->x[0] = rfsea_twomass_q_sat_(((int64_t)1349304 * theta_m + (int64_t)13657 * x_s + INT64_C(8192)) >> 14,
                           INT32_C(820158871), &unused_, RFSEA_TWOMASS_Q_STATUS_STATE);
    kf->x[1] = rfsea_twomass_q_sat_(((int64_t)10482 * x_s + INT64_C(16)) >> 5,
                           INT32_C(896005299), &unused_, RFSEA_TWOMASS_Q_STATUS_STATE);
    kf->x[2] = rfsea_twomass_q_sat_(((int64_t)9970 * x_s + INT64_C(8192)) >> 14,
                           INT32_C(383111352), &unused_, RFSEA_TWOMASS_Q_STATUS_STATE);
    kf->x[3] = rfsea_twomass_q_sat_(((int64_t)-10312 * x_s + INT64_C(16384)) >> 15,
                           INT32_C(912583209), &unused_, RFSEA_TWOMASS_Q_STATUS_STATE);
    kf->x[4] = rfsea_twomass_q_sat_(((int64_t)11310 * x_s + INT64_C(8)) >> 4,
                           INT32_C(741081088), &unused_, RFSEA_TWOMASS_Q_STATUS_STATE);
    (void)unused_;
}

/* Update with the counts y[k], then predict with the inputs u[k]; returns the
 * estimate of F_ext at k in RFSEA_TWOMASS_Q_EST_LSB.
 * Fused: x[k+1|k] = x + (Ad - I) x + (Ad M) e + Bd u with e = y - C x. */
RFSEA_TWOMASS_Q_INLINE int32_t rfsea_twomass_kfq_step(rfsea_twomass_kfq_t *kf, int32_t tau_m, int32_t theta_m, int32_t x_s)
{
    const int32_t u0_ = rfsea_twomass_q_sat_(tau_m, RFSEA_TWOMASS_Q_U_MAX_TAU_M, &kf->status, RFSEA_TWOMASS_Q_STATUS_INPUT);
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
#if !RFSEA_TWOMASS_Q_WIDE_MULTIPLY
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
#else
    const int32_t x4_h_ = x4_ >> 16;
#endif
    if (theta_m <= RFSEA_TWOMASS_Q_Y_MAX_THETA_M && theta_m >= -RFSEA_TWOMASS_Q_Y_MAX_THETA_M && x_s <= RFSEA_TWOMASS_Q_Y_MAX_X_S && x_s >= -RFSEA_TWOMASS_Q_Y_MAX_X_S) {
        int64_t cx_;
        {
#if RFSEA_TWOMASS_Q_WIDE_MULTIPLY
            int32_t acc_ = INT32_C(1);
            acc_ += (int32_t)(((int64_t)50930 * x0_) >> 15);
            cx_ = acc_ >> 1;
#else
            int32_t acc_ = INT32_C(1);
            acc_ += (int32_t)50930 * x0_h_ * INT32_C(2) + (int32_t)((50930u * (uint32_t)x0_l_) >> 15);
            cx_ = acc_ >> 1;
#endif
        }
        e0_ = rfsea_twomass_q_sat_((int64_t)theta_m * INT64_C(64) - cx_, INT32_C(771582662), &kf->status, RFSEA_TWOMASS_Q_STATUS_STATE);
        {
#if RFSEA_TWOMASS_Q_WIDE_MULTIPLY
            int32_t acc_ = INT32_C(1);
            acc_ += (int32_t)(((int64_t)51200 * x1_) >> 15);
            cx_ = acc_ >> 1;
#else
            int32_t acc_ = INT32_C(1);
            acc_ += (int32_t)51200 * x1_h_ * INT32_C(2) + (int32_t)((51200u * (uint32_t)x1_l_) >> 15);
            cx_ = acc_ >> 1;
#endif
        }
        e1_ = rfsea_twomass_q_sat_((int64_t)x_s * INT64_C(256) - cx_, INT32_C(968439596), &kf->status, RFSEA_TWOMASS_Q_STATUS_STATE);
    } else {
        kf->status |= RFSEA_TWOMASS_Q_STATUS_RANGE;   /* prediction only */
    }
    {
#if !RFSEA_TWOMASS_Q_WIDE_MULTIPLY
        const int32_t e0_h_ = e0_ >> 16;
        const int32_t e0_l_ = e0_ & 0xFFFF;
        const int32_t e1_h_ = e1_ >> 16;
        const int32_t e1_l_ = e1_ & 0xFFFF;
        const int32_t u0_h_ = u0_ >> 16;
        const int32_t u0_l_ = u0_ & 0xFFFF;
#endif
        {
#if RFSEA_TWOMASS_Q_WIDE_MULTIPLY
            int64_t acc_ = (int64_t)kf->x[0] * INT64_C(64) + INT64_C(32);
            acc_ += ((int64_t)42689 * e0_) >> 8;
            acc_ -= ((int64_t)46224 * e1_) >> 16;
            acc_ += ((int64_t)40831 * u0_) >> 12;
            acc_ += ((int64_t)45912 * x1_) >> 19;
            acc_ += ((int64_t)33398 * x2_) >> 8;
            acc_ += ((int64_t)62582 * x3_) >> 22;
            acc_ += ((int32_t)60378 * x4_h_) >> 16;
            d0_ = acc_ >> 6;
#else
            int32_t p_ = 0, g4_ = 0, g6_ = 0, g8_ = 0;
            int64_t acc_;
            p_ += (int32_t)((42689u * (uint32_t)e0_l_) >> 8);
            p_ -= (int32_t)46224 * e1_h_ + (int32_t)((46224u * (uint32_t)e1_l_) >> 16);
            p_ += (int32_t)((40831u * (uint32_t)u0_l_) >> 12);
            p_ += ((int32_t)45912 * x1_h_ + (int32_t)((45912u * (uint32_t)x1_l_) >> 16)) >> 3;
            p_ += (int32_t)((33398u * (uint32_t)x2_l_) >> 8);
            p_ += ((int32_t)62582 * x3_h_ + (int32_t)((62582u * (uint32_t)x3_l_) >> 16)) >> 6;
            p_ += ((int32_t)60378 * x4_h_) >> 16;
            g4_ += (int32_t)40831 * u0_h_;
            g6_ += kf->x[0];
            g8_ += (int32_t)42689 * e0_h_;
            g8_ += (int32_t)33398 * x2_h_;
            acc_ = INT64_C(32) + p_ + (int64_t)(g4_ >> 28) * INT64_C(4294967296) + (int64_t)((uint32_t)g4_ << 4) + (int64_t)(g6_ >> 26) * INT64_C(4294967296) + (int64_t)((uint32_t)g6_ << 6) + (int64_t)(g8_ >> 24) * INT64_C(4294967296) + (int64_t)((uint32_t)g8_ << 8);
            d0_ = acc_ >> 6;
#endif
        }
        {
#if RFSEA_TWOMASS_Q_WIDE_MULTIPLY
            int64_t acc_ = (int64_t)kf->x[1] * INT64_C(64) + INT64_C(32);
            acc_ -= ((int64_t)51701 * e0_) >> 12;
            acc_ += ((int64_t)35409 * e1_) >> 9;
            acc_ -= ((int64_t)42574 * u0_) >> 15;
            acc_ -= ((int64_t)37735 * x1_) >> 18;
            acc_ -= ((int64_t)65424 * x2_) >> 23;
            acc_ += ((int64_t)33357 * x3_) >> 10;
            acc_ += ((int64_t)64432 * x4_) >> 20;
            d1_ = acc_ >> 6;
#else
            int32_t p_ = 0, g1_ = 0, g4_ = 0, g6_ = 0, g7_ = 0;
            int64_t acc_;
            p_ -= (int32_t)((51701u * (uint32_t)e0_l_) >> 12);
            p_ += (int32_t)((35409u * (uint32_t)e1_l_) >> 9);
            p_ -= (int32_t)((42574u * (uint32_t)u0_l_) >> 15);
            p_ -= ((int32_t)37735 * x1_h_ + (int32_t)((37735u * (uint32_t)x1_l_) >> 16)) >> 2;
            p_ -= ((int32_t)65424 * x2_h_ + (int32_t)((65424u * (uint32_t)x2_l_) >> 16)) >> 7;
            p_ += (int32_t)((33357u * (uint32_t)x3_l_) >> 10);
            p_ += ((int32_t)64432 * x4_h_ + (int32_t)((64432u * (uint32_t)x4_l_) >> 16)) >> 4;
            g1_ -= (int32_t)42574 * u0_h_;
            g4_ -= (int32_t)51701 * e0_h_;
            g6_ += kf->x[1];
            g6_ += (int32_t)33357 * x3_h_;
            g7_ += (int32_t)35409 * e1_h_;
            acc_ = INT64_C(32) + p_ + (int64_t)(g1_ >> 31) * INT64_C(4294967296) + (int64_t)((uint32_t)g1_ << 1) + (int64_t)(g4_ >> 28) * INT64_C(4294967296) + (int64_t)((uint32_t)g4_ << 4) + (int64_t)(g6_ >> 26) * INT64_C(4294967296) + (int64_t)((uint32_t)g6_ << 6) + (int64_t)(g7_ >> 25) * INT64_C(4294967296) + (int64_t)((uint32_t)g7_ << 7);
            d1_ = acc_ >> 6;
#endif
        }
        {
#if RFSEA_TWOMASS_Q_WIDE_MULTIPLY
            int64_t acc_ = (int64_t)kf->x[2] * INT64_C(64) + INT64_C(32);
            acc_ += ((int64_t)43620 * e0_) >> 10;
            acc_ -= ((int64_t)46251 * e1_) >> 18;
            acc_ += ((int64_t)39811 * u0_) >> 12;
            acc_ += ((int64_t)44749 * x1_) >> 19;
            acc_ -= ((int64_t)39138 * x2_) >> 16;
            acc_ += ((int64_t)45755 * x3_) >> 21;
            acc_ += ((int64_t)58901 * x4_) >> 31;
            d2_ = acc_ >> 6;
#else
            int32_t p_ = 0, g4_ = 0, g6_ = 0;
            int64_t acc_;
            p_ += (int32_t)((43620u * (uint32_t)e0_l_) >> 10);
            p_ -= ((int32_t)46251 * e1_h_ + (int32_t)((46251u * (uint32_t)e1_l_) >> 16)) >> 2;
            p_ += (int32_t)((39811u * (uint32_t)u0_l_) >> 12);
            p_ += ((int32_t)44749 * x1_h_ + (int32_t)((44749u * (uint32_t)x1_l_) >> 16)) >> 3;
            p_ -= (int32_t)39138 * x2_h_ + (int32_t)((39138u * (uint32_t)x2_l_) >> 16);
            p_ += ((int32_t)45755 * x3_h_ + (int32_t)((45755u * (uint32_t)x3_l_) >> 16)) >> 5;
            p_ += ((int32_t)58901 * x4_h_ + (int32_t)((58901u * (uint32_t)x4_l_) >> 16)) >> 15;
            g4_ += (int32_t)39811 * u0_h_;
            g6_ += kf->x[2];
            g6_ += (int32_t)43620 * e0_h_;
            acc_ = INT64_C(32) + p_ + (int64_t)(g4_ >> 28) * INT64_C(4294967296) + (int64_t)((uint32_t)g4_ << 4) + (int64_t)(g6_ >> 26) * INT64_C(4294967296) + (int64_t)((uint32_t)g6_ << 6);
            d2_ = acc_ >> 6;
#endif
        }
        {
#if RFSEA_TWOMASS_Q_WIDE_MULTIPLY
            int64_t acc_ = (int64_t)kf->x[3] * INT64_C(64) + INT64_C(32);
            acc_ -= ((int64_t)65398 * e0_) >> 12;
            acc_ += ((int64_t)47867 * e1_) >> 10;
            acc_ -= ((int64_t)41495 * u0_) >> 13;
            acc_ -= ((int64_t)36774 * x1_) >> 16;
            acc_ -= ((int64_t)63658 * x2_) >> 21;
            acc_ -= ((int64_t)52357 * x3_) >> 16;
            acc_ += ((int64_t)62790 * x4_) >> 18;
            d3_ = acc_ >> 6;
#else
            int32_t p_ = 0, g3_ = 0, g4_ = 0, g6_ = 0;
            int64_t acc_;
            p_ -= (int32_t)((65398u * (uint32_t)e0_l_) >> 12);
            p_ += (int32_t)((47867u * (uint32_t)e1_l_) >> 10);
            p_ -= (int32_t)((41495u * (uint32_t)u0_l_) >> 13);
            p_ -= (int32_t)36774 * x1_h_ + (int32_t)((36774u * (uint32_t)x1_l_) >> 16);
            p_ -= ((int32_t)63658 * x2_h_ + (int32_t)((63658u * (uint32_t)x2_l_) >> 16)) >> 5;
            p_ -= (int32_t)52357 * x3_h_ + (int32_t)((52357u * (uint32_t)x3_l_) >> 16);
            p_ += ((int32_t)62790 * x4_h_ + (int32_t)((62790u * (uint32_t)x4_l_) >> 16)) >> 2;
            g3_ -= (int32_t)41495 * u0_h_;
            g4_ -= (int32_t)65398 * e0_h_;
            g6_ += kf->x[3];
            g6_ += (int32_t)47867 * e1_h_;
            acc_ = INT64_C(32) + p_ + (int64_t)(g3_ >> 29) * INT64_C(4294967296) + (int64_t)((uint32_t)g3_ << 3) + (int64_t)(g4_ >> 28) * INT64_C(4294967296) + (int64_t)((uint32_t)g4_ << 4) + (int64_t)(g6_ >> 26) * INT64_C(4294967296) + (int64_t)((uint32_t)g6_ << 6);
            d3_ = acc_ >> 6;
#endif
        }
        {
#if RFSEA_TWOMASS_Q_WIDE_MULTIPLY
            int64_t acc_ = (int64_t)kf->x[4] * INT64_C(64) + INT64_C(32);
            acc_ += ((int64_t)38258 * e0_) >> 7;
            acc_ += ((int64_t)36950 * e1_) >> 4;
            d4_ = acc_ >> 6;
#else
            int32_t p_ = 0, g6_ = 0, g9_ = 0, g12_ = 0;
            int64_t acc_;
            p_ += (int32_t)((38258u * (uint32_t)e0_l_) >> 7);
            p_ += (int32_t)((36950u * (uint32_t)e1_l_) >> 4);
            g6_ += kf->x[4];
            g9_ += (int32_t)38258 * e0_h_;
            g12_ += (int32_t)36950 * e1_h_;
            acc_ = INT64_C(32) + p_ + (int64_t)(g6_ >> 26) * INT64_C(4294967296) + (int64_t)((uint32_t)g6_ << 6) + (int64_t)(g9_ >> 23) * INT64_C(4294967296) + (int64_t)((uint32_t)g9_ << 9) + (int64_t)(g12_ >> 20) * INT64_C(4294967296) + (int64_t)((uint32_t)g12_ << 12);
            d4_ = acc_ >> 6;
#endif
        }
    }
    kf->x[0] = rfsea_twomass_q_sat_(d0_, INT32_C(820158871), &kf->status, RFSEA_TWOMASS_Q_STATUS_STATE);
    kf->x[1] = rfsea_twomass_q_sat_(d1_, INT32_C(896005299), &kf->status, RFSEA_TWOMASS_Q_STATUS_STATE);
    kf->x[2] = rfsea_twomass_q_sat_(d2_, INT32_C(383111352), &kf->status, RFSEA_TWOMASS_Q_STATUS_STATE);
    kf->x[3] = rfsea_twomass_q_sat_(d3_, INT32_C(912583209), &kf->status, RFSEA_TWOMASS_Q_STATUS_STATE);
    kf->x[4] = rfsea_twomass_q_sat_(d4_, INT32_C(741081088), &kf->status, RFSEA_TWOMASS_Q_STATUS_STATE);
    return kf->x[4];  /* a random walk predicts itself: x[k+1|k] = x[k|k] */
}

/* The integer EFO: the Q filters of rfsea_twomass_observer.h's EFO in Q formats of
 * their signals' counts, xi[j * 2 + i] the i-th derivative of signal j's filtered
 * counts in counts / 2^gain (per s^i), saturated at its l1 bound
 * (RFSEA_TWOMASS_Q_STATUS_STATE); the estimate in RFSEA_TWOMASS_Q_EST_LSB, saturated at
 * RFSEA_TWOMASS_Q_EST_MAX. Rows as the Kalman filter's, on the deviations from rest
 * xi - rest y (so rounding a coefficient cannot move a filter's DC gain):
 *   xi[0] theta_m: counts / 2^9, |xi| <= 1073741823, rest 512 y
 *   xi[1] theta_m': counts / 2^2, |xi| <= 971942321, rest 0 y
 *   xi[2] x_s: counts / 2^10, |xi| <= 1073741823, rest 1024 y
 *   xi[3] x_s': counts / 2^3, |xi| <= 971942321, rest 0 y
 * 0 int32 and 5 int64 accumulators (the largest 2^39.6), 21 int64 additions,
 * 13 two-product and 0 one-product terms a step. A sample beyond its accepted counts leaves
 * the filters as they are and returns the last estimate (RFSEA_TWOMASS_Q_STATUS_RANGE). */
typedef struct {
    int32_t xi[4];
    int32_t estimate;
    uint_least8_t status;
} rfsea_twomass_efoq_t;

RFSEA_TWOMASS_Q_INLINE void rfsea_twomass_efoq_init(rfsea_twomass_efoq_t *efo)
{
    efo->xi[0] = 0;
    efo->xi[1] = 0;
    efo->xi[2] = 0;
    efo->xi[3] = 0;
    efo->estimate = 0;
    efo->status = 0u;
}

/* Start at rest at the counts y: every filter at its signal, the estimate the
 * static one. Counts beyond their limits start from zero, with the range flag. */
RFSEA_TWOMASS_Q_INLINE void rfsea_twomass_efoq_init_from(rfsea_twomass_efoq_t *efo, int32_t theta_m, int32_t x_s)
{
    uint_least8_t unused_ = 0u;  /* the rest is within the bounds by construction */
    int64_t est_;
    rfsea_twomass_efoq_init(efo);
    if (!(theta_m <= RFSEA_TWOMASS_Q_Y_MAX_THETA_M && theta_m >= -RFSEA_TWOMASS_Q_Y_MAX_THETA_M && x_s <= RFSEA_TWOMASS_Q_Y_MAX_X_S && x_s >= -RFSEA_TWOMASS_Q_Y_MAX_X_S)) {
        efo->status = RFSEA_TWOMASS_Q_STATUS_RANGE;
        return;
    }
    efo->xi[0] = theta_m * INT32_C(512);
    efo->xi[2] = x_s * INT32_C(1024);
    {
        const int32_t x0_ = 0;
        const int32_t x1_ = 0;
        const int32_t x2_ = 0;
        const int32_t x3_ = 0;
        const int32_t y1_ = x_s;
#if !RFSEA_TWOMASS_Q_WIDE_MULTIPLY
        const int32_t x0_h_ = x0_ >> 16;
        const int32_t x0_l_ = x0_ & 0xFFFF;
        const int32_t x1_h_ = x1_ >> 16;
        const int32_t x1_l_ = x1_ & 0xFFFF;
        const int32_t x2_h_ = x2_ >> 16;
        const int32_t x2_l_ = x2_ & 0xFFFF;
        const int32_t x3_h_ = x3_ >> 16;
        const int32_t x3_l_ = x3_ & 0xFFFF;
        const int32_t y1_h_ = y1_ >> 16;
        const int32_t y1_l_ = y1_ & 0xFFFF;
#endif
        {
#if RFSEA_TWOMASS_Q_WIDE_MULTIPLY
            int64_t acc_ = INT64_C(32);
            acc_ -= ((int64_t)60809 * x0_) >> 12;
            acc_ -= ((int64_t)49618 * x1_) >> 11;
            acc_ -= ((int64_t)46744 * x2_) >> 8;
            acc_ -= ((int64_t)47009 * x3_) >> 7;
            acc_ += (int64_t)45232 * y1_;
            est_ = acc_ >> 6;
#else
            int32_t p_ = 0, g4_ = 0, g5_ = 0, g8_ = 0, g9_ = 0, g16_ = 0;
            int64_t acc_;
            p_ -= (int32_t)((60809u * (uint32_t)x0_l_) >> 12);
            p_ -= (int32_t)((49618u * (uint32_t)x1_l_) >> 11);
            p_ -= (int32_t)((46744u * (uint32_t)x2_l_) >> 8);
            p_ -= (int32_t)((47009u * (uint32_t)x3_l_) >> 7);
            g4_ -= (int32_t)60809 * x0_h_;
            g5_ -= (int32_t)49618 * x1_h_;
            g8_ -= (int32_t)46744 * x2_h_;
            g9_ -= (int32_t)47009 * x3_h_;
            g16_ += (int32_t)45232 * y1_h_;
            acc_ = INT64_C(32) + p_ + (int64_t)(g4_ >> 28) * INT64_C(4294967296) + (int64_t)((uint32_t)g4_ << 4) + (int64_t)(g5_ >> 27) * INT64_C(4294967296) + (int64_t)((uint32_t)g5_ << 5) + (int64_t)(g8_ >> 24) * INT64_C(4294967296) + (int64_t)((uint32_t)g8_ << 8) + (int64_t)(g9_ >> 23) * INT64_C(4294967296) + (int64_t)((uint32_t)g9_ << 9) + (int64_t)(g16_ >> 16) * INT64_C(4294967296) + (int64_t)((uint32_t)g16_ << 16);
            acc_ += (int64_t)(45232u * (uint32_t)y1_l_);
            est_ = acc_ >> 6;
#endif
        }
    }
    efo->estimate = rfsea_twomass_q_sat_(est_, RFSEA_TWOMASS_Q_EST_MAX, &unused_, RFSEA_TWOMASS_Q_STATUS_STATE);
    (void)unused_;
}

/* One sample: the estimate from the old filter states and the counts y[k] (as
 * the float EFO), then the new filter states; returns it in RFSEA_TWOMASS_Q_EST_LSB. */
RFSEA_TWOMASS_Q_INLINE int32_t rfsea_twomass_efoq_step(rfsea_twomass_efoq_t *efo, int32_t theta_m, int32_t x_s)
{
    int64_t est_;
    int64_t d0_;
    int64_t d1_;
    int64_t d2_;
    int64_t d3_;
    if (!(theta_m <= RFSEA_TWOMASS_Q_Y_MAX_THETA_M && theta_m >= -RFSEA_TWOMASS_Q_Y_MAX_THETA_M && x_s <= RFSEA_TWOMASS_Q_Y_MAX_X_S && x_s >= -RFSEA_TWOMASS_Q_Y_MAX_X_S)) {
        efo->status |= RFSEA_TWOMASS_Q_STATUS_RANGE;   /* the filters hold */
        return efo->estimate;
    }
    {
        const int32_t x0_ = efo->xi[0] - theta_m * INT32_C(512);
        const int32_t x1_ = efo->xi[1];
        const int32_t x2_ = efo->xi[2] - x_s * INT32_C(1024);
        const int32_t x3_ = efo->xi[3];
        const int32_t y1_ = x_s;
#if !RFSEA_TWOMASS_Q_WIDE_MULTIPLY
        const int32_t x0_h_ = x0_ >> 16;
        const int32_t x0_l_ = x0_ & 0xFFFF;
        const int32_t x1_h_ = x1_ >> 16;
        const int32_t x1_l_ = x1_ & 0xFFFF;
        const int32_t x2_h_ = x2_ >> 16;
        const int32_t x2_l_ = x2_ & 0xFFFF;
        const int32_t x3_h_ = x3_ >> 16;
        const int32_t x3_l_ = x3_ & 0xFFFF;
        const int32_t y1_h_ = y1_ >> 16;
        const int32_t y1_l_ = y1_ & 0xFFFF;
#endif
        {
#if RFSEA_TWOMASS_Q_WIDE_MULTIPLY
            int64_t acc_ = INT64_C(32);
            acc_ -= ((int64_t)60809 * x0_) >> 12;
            acc_ -= ((int64_t)49618 * x1_) >> 11;
            acc_ -= ((int64_t)46744 * x2_) >> 8;
            acc_ -= ((int64_t)47009 * x3_) >> 7;
            acc_ += (int64_t)45232 * y1_;
            est_ = acc_ >> 6;
#else
            int32_t p_ = 0, g4_ = 0, g5_ = 0, g8_ = 0, g9_ = 0, g16_ = 0;
            int64_t acc_;
            p_ -= (int32_t)((60809u * (uint32_t)x0_l_) >> 12);
            p_ -= (int32_t)((49618u * (uint32_t)x1_l_) >> 11);
            p_ -= (int32_t)((46744u * (uint32_t)x2_l_) >> 8);
            p_ -= (int32_t)((47009u * (uint32_t)x3_l_) >> 7);
            g4_ -= (int32_t)60809 * x0_h_;
            g5_ -= (int32_t)49618 * x1_h_;
            g8_ -= (int32_t)46744 * x2_h_;
            g9_ -= (int32_t)47009 * x3_h_;
            g16_ += (int32_t)45232 * y1_h_;
            acc_ = INT64_C(32) + p_ + (int64_t)(g4_ >> 28) * INT64_C(4294967296) + (int64_t)((uint32_t)g4_ << 4) + (int64_t)(g5_ >> 27) * INT64_C(4294967296) + (int64_t)((uint32_t)g5_ << 5) + (int64_t)(g8_ >> 24) * INT64_C(4294967296) + (int64_t)((uint32_t)g8_ << 8) + (int64_t)(g9_ >> 23) * INT64_C(4294967296) + (int64_t)((uint32_t)g9_ << 9) + (int64_t)(g16_ >> 16) * INT64_C(4294967296) + (int64_t)((uint32_t)g16_ << 16);
            acc_ += (int64_t)(45232u * (uint32_t)y1_l_);
            est_ = acc_ >> 6;
#endif
        }
        {
#if RFSEA_TWOMASS_Q_WIDE_MULTIPLY
            int64_t acc_ = (int64_t)efo->xi[0] * INT64_C(64) + INT64_C(32);
            acc_ -= ((int64_t)44483 * x0_) >> 16;
            acc_ += ((int64_t)57691 * x1_) >> 13;
            d0_ = acc_ >> 6;
#else
            int32_t p_ = 0, g3_ = 0, g6_ = 0;
            int64_t acc_;
            p_ -= (int32_t)44483 * x0_h_ + (int32_t)((44483u * (uint32_t)x0_l_) >> 16);
            p_ += (int32_t)((57691u * (uint32_t)x1_l_) >> 13);
            g3_ += (int32_t)57691 * x1_h_;
            g6_ += efo->xi[0];
            acc_ = INT64_C(32) + p_ + (int64_t)(g3_ >> 29) * INT64_C(4294967296) + (int64_t)((uint32_t)g3_ << 3) + (int64_t)(g6_ >> 26) * INT64_C(4294967296) + (int64_t)((uint32_t)g6_ << 6);
            d0_ = acc_ >> 6;
#endif
        }
        {
#if RFSEA_TWOMASS_Q_WIDE_MULTIPLY
            int64_t acc_ = (int64_t)efo->xi[1] * INT64_C(64) + INT64_C(32);
            acc_ -= ((int64_t)43441 * x0_) >> 12;
            acc_ -= ((int64_t)36789 * x1_) >> 11;
            d1_ = acc_ >> 6;
#else
            int32_t p_ = 0, g4_ = 0, g5_ = 0, g6_ = 0;
            int64_t acc_;
            p_ -= (int32_t)((43441u * (uint32_t)x0_l_) >> 12);
            p_ -= (int32_t)((36789u * (uint32_t)x1_l_) >> 11);
            g4_ -= (int32_t)43441 * x0_h_;
            g5_ -= (int32_t)36789 * x1_h_;
            g6_ += efo->xi[1];
            acc_ = INT64_C(32) + p_ + (int64_t)(g4_ >> 28) * INT64_C(4294967296) + (int64_t)((uint32_t)g4_ << 4) + (int64_t)(g5_ >> 27) * INT64_C(4294967296) + (int64_t)((uint32_t)g5_ << 5) + (int64_t)(g6_ >> 26) * INT64_C(4294967296) + (int64_t)((uint32_t)g6_ << 6);
            d1_ = acc_ >> 6;
#endif
        }
        {
#if RFSEA_TWOMASS_Q_WIDE_MULTIPLY
            int64_t acc_ = (int64_t)efo->xi[2] * INT64_C(64) + INT64_C(32);
            acc_ -= ((int64_t)44483 * x2_) >> 16;
            acc_ += ((int64_t)57691 * x3_) >> 13;
            d2_ = acc_ >> 6;
#else
            int32_t p_ = 0, g3_ = 0, g6_ = 0;
            int64_t acc_;
            p_ -= (int32_t)44483 * x2_h_ + (int32_t)((44483u * (uint32_t)x2_l_) >> 16);
            p_ += (int32_t)((57691u * (uint32_t)x3_l_) >> 13);
            g3_ += (int32_t)57691 * x3_h_;
            g6_ += efo->xi[2];
            acc_ = INT64_C(32) + p_ + (int64_t)(g3_ >> 29) * INT64_C(4294967296) + (int64_t)((uint32_t)g3_ << 3) + (int64_t)(g6_ >> 26) * INT64_C(4294967296) + (int64_t)((uint32_t)g6_ << 6);
            d2_ = acc_ >> 6;
#endif
        }
        {
#if RFSEA_TWOMASS_Q_WIDE_MULTIPLY
            int64_t acc_ = (int64_t)efo->xi[3] * INT64_C(64) + INT64_C(32);
            acc_ -= ((int64_t)43441 * x2_) >> 12;
            acc_ -= ((int64_t)36789 * x3_) >> 11;
            d3_ = acc_ >> 6;
#else
            int32_t p_ = 0, g4_ = 0, g5_ = 0, g6_ = 0;
            int64_t acc_;
            p_ -= (int32_t)((43441u * (uint32_t)x2_l_) >> 12);
            p_ -= (int32_t)((36789u * (uint32_t)x3_l_) >> 11);
            g4_ -= (int32_t)43441 * x2_h_;
            g5_ -= (int32_t)36789 * x3_h_;
            g6_ += efo->xi[3];
            acc_ = INT64_C(32) + p_ + (int64_t)(g4_ >> 28) * INT64_C(4294967296) + (int64_t)((uint32_t)g4_ << 4) + (int64_t)(g5_ >> 27) * INT64_C(4294967296) + (int64_t)((uint32_t)g5_ << 5) + (int64_t)(g6_ >> 26) * INT64_C(4294967296) + (int64_t)((uint32_t)g6_ << 6);
            d3_ = acc_ >> 6;
#endif
        }
    }
    efo->xi[0] = rfsea_twomass_q_sat_(d0_, INT32_C(1073741823), &efo->status, RFSEA_TWOMASS_Q_STATUS_STATE);
    efo->xi[1] = rfsea_twomass_q_sat_(d1_, INT32_C(971942321), &efo->status, RFSEA_TWOMASS_Q_STATUS_STATE);
    efo->xi[2] = rfsea_twomass_q_sat_(d2_, INT32_C(1073741823), &efo->status, RFSEA_TWOMASS_Q_STATUS_STATE);
    efo->xi[3] = rfsea_twomass_q_sat_(d3_, INT32_C(971942321), &efo->status, RFSEA_TWOMASS_Q_STATUS_STATE);
    efo->estimate = rfsea_twomass_q_sat_(est_, RFSEA_TWOMASS_Q_EST_MAX, &efo->status, RFSEA_TWOMASS_Q_STATUS_STATE);
    return efo->estimate;
}

#ifdef __cplusplus
}
#endif

#endif /* RFSEA_TWOMASS_OBSERVER_Q_H */
