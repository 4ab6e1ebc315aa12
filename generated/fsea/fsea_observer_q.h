/* fsea_observer_q.h: generated from templates/observer_q.h.j2 by rfsea-gen 0.1.0.
 * Do not edit: change the topology file and run `rfsea-gen generate fsea.toml`.
 *
 * Force-sensing SEA: grounded stator, spring between the screw nut and the load
 * Topology file fsea.toml, sha256 b80ab9139d86ec8b02fc4f7a43c91e05bbc4c1b7009ce7f612fb71df8a00726e
 *
 * Integer-only Kalman filter: the steady-state filter of fsea_observer.h
 * in 32-bit integers with 64-bit sums, for cores without an FPU (Cortex-M0,
 * M0+, M3). No float or double anywhere in a function; the _LSB macros are
 * documentation and conversion constants only.
 *
 * Use:
 *   #include "fsea_observer_q.h"
 *   fsea_kfq_t kf;   fsea_kfq_init_from(&kf, theta_m, x_s);   (or fsea_kfq_init(&kf): from zero)
 *   every sample, the inputs held over the period, then the measured counts:
 *     int32_t F = fsea_kfq_step(&kf, tau_m, theta_m, x_s);
 *   F * FSEA_Q_EST_LSB is the estimate of F_ext [N].
 *
 * Units (one count of each is worth its _LSB, in SI):
 *   input tau_m: FSEA_Q_U_LSB_TAU_M = 2^-17 N*m; full scale 6337.932055615801,
 *     saturated at +-FSEA_Q_U_MAX_TAU_M = 830725430 counts (FSEA_Q_STATUS_INPUT);
 *   measured theta_m: raw sensor counts, FSEA_Q_Y_LSB_THETA_M = 0.0003141592653589793 rad;
 *     accepted while |counts| <= FSEA_Q_Y_MAX_THETA_M = 2097152 (2^21.0);
 *   measured x_s: raw sensor counts, FSEA_Q_Y_LSB_X_S = 1.220703125e-06 m;
 *     accepted while |counts| <= FSEA_Q_Y_MAX_X_S = 1048576 (2^20.0);
 *   estimate: FSEA_Q_EST_LSB = 2^-12 N; saturated at +-FSEA_Q_EST_MAX = 741081088
 *     (full scale 180928.0 N).
 *
 * State formats (Q formats of the SI unit: x = X * LSB), from the l1 bound of
 * the filter x+ = Phi x + Ad M y + Bd u (Phi = Ad (I - M C)) with the counts
 * at their limits and the inputs at full scale; each
 * state saturates at its bound (FSEA_Q_STATUS_STATE):
 *   x[0] theta_m [rad]: LSB 2^-18, |X| <= 819787272 (3127.240264892578 rad)
 *   x[1] x_l [m]: LSB 2^-28, |X| <= 873326791 (3.2533958218991756 m)
 *   x[2] theta_m_dot [rad/s]: LSB 2^-7, |X| <= 383010729 (2992271.3203125 rad/s)
 *   x[3] x_l_dot [m/s]: LSB 2^-18, |X| <= 441799385 (1685.3309059143066 m/s)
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
 * is 2^57.8, below 2^62, so no signed overflow can occur for any
 * arguments (rfsea_gen.fixed.check_bounds). 13 short and 26 long products a step.
 * Requires a compiler whose >> of a negative signed integer is arithmetic
 * (GCC, Clang, Arm Compiler, IAR: checked at compile time below).
 *
 * Faults (status flags, set until the next init or init_from; the same
 * values as the float header's):
 *   FSEA_Q_STATUS_RANGE  a sample beyond its accepted counts: the correction is
 *                        skipped, the estimate is the prediction;
 *   FSEA_Q_STATUS_INPUT  an input beyond its full scale: saturated;
 *   FSEA_Q_STATUS_STATE  a state, innovation or the estimate saturated.
 * The result is always within +-FSEA_Q_EST_MAX.
 *
 * Define FSEA_Q_INLINE before the include for a compiler without C99 inline
 * (Keil ARMCC 5: __inline); it defaults to static inline. FSEA_Q_WIDE_MULTIPLY
 * (below) chooses the products: the split ones (0, the default on a
 * Cortex-M0/M0+) or 32 x 32 -> 64 ones (1, the default on a Cortex-M3/M4/M7
 * and 64-bit hosts); both compute the same exact sums, so the same bits.
 */
#ifndef FSEA_OBSERVER_Q_H
#define FSEA_OBSERVER_Q_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#ifndef FSEA_Q_INLINE
#if defined(__cplusplus) || (defined(__STDC_VERSION__) && __STDC_VERSION__ >= 199901L)
#define FSEA_Q_INLINE static inline
#else
#define FSEA_Q_INLINE static __inline
#endif
#endif

/* 1: products as (int64_t)c * v, for cores with a 32 x 32 -> 64 multiply
 * (Cortex-M3/M4/M7: SMLAL; 64-bit hosts); 0: the split 16 x 16 -> 32 products
 * for a Cortex-M0/M0+ (no call to __aeabi_lmul). Both give the same bits. */
#ifndef FSEA_Q_WIDE_MULTIPLY
#if defined(__ARM_ARCH_7M__) || defined(__ARM_ARCH_7EM__) || defined(__ARM_ARCH_8M_MAIN__) \
    || defined(__x86_64__) || defined(__aarch64__) || defined(_M_X64)
#define FSEA_Q_WIDE_MULTIPLY 1
#else
#define FSEA_Q_WIDE_MULTIPLY 0
#endif
#endif

/* the split and the rounding need an arithmetic >> of negative integers */
typedef char fsea_q_arithmetic_shift_[((-8) >> 1) == -4 ? 1 : -1];

#define FSEA_Q_N_STATES 5
#define FSEA_Q_STATUS_INPUT 2u
#define FSEA_Q_STATUS_RANGE 4u
#define FSEA_Q_STATUS_STATE 8u
#define FSEA_Q_U_LSB_TAU_M 7.62939453125e-06  /* N*m per count */
#define FSEA_Q_U_MAX_TAU_M INT32_C(830725430)
#define FSEA_Q_Y_LSB_THETA_M 0.0003141592653589793  /* rad per count */
#define FSEA_Q_Y_MAX_THETA_M INT32_C(2097152)
#define FSEA_Q_Y_LSB_X_S 1.220703125e-06  /* m per count */
#define FSEA_Q_Y_MAX_X_S INT32_C(1048576)
#define FSEA_Q_EST_LSB 0.000244140625  /* N per count */
#define FSEA_Q_EST_MAX INT32_C(741081088)
#define FSEA_Q_X_LSB_THETA_M 3.814697265625e-06  /* rad per count */
#define FSEA_Q_X_LSB_X_L 3.725290298461914e-09  /* m per count */
#define FSEA_Q_X_LSB_THETA_M_DOT 0.0078125  /* rad/s per count */
#define FSEA_Q_X_LSB_X_L_DOT 3.814697265625e-06  /* m/s per count */
#define FSEA_Q_X_LSB_F_EXT 0.000244140625  /* N per count */

/* Between calls x holds x[k|k-1], each state in its LSB. */
typedef struct {
    int32_t x[5];
    unsigned int status;
} fsea_kfq_t;

/* v saturated at +-limit (limit > 0), with flag set in *status when it was beyond */
FSEA_Q_INLINE int32_t fsea_q_sat_(int64_t v, int32_t limit, unsigned int *status,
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

FSEA_Q_INLINE void fsea_kfq_init(fsea_kfq_t *kf)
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
FSEA_Q_INLINE void fsea_kfq_init_from(fsea_kfq_t *kf, int32_t theta_m, int32_t x_s)
{
    unsigned int unused_ = 0u;  /* the rest is within the bounds by construction */
    fsea_kfq_init(kf);
    if (!(theta_m <= FSEA_Q_Y_MAX_THETA_M && theta_m >= -FSEA_Q_Y_MAX_THETA_M && x_s <= FSEA_Q_Y_MAX_X_S && x_s >= -FSEA_Q_Y_MAX_X_S)) {
        kf->status = FSEA_Q_STATUS_RANGE;
        return;
    }
    kf->x[0] = fsea_q_sat_(((int64_t)1349304 * theta_m + (int64_t)13656 * x_s + INT64_C(8192)) >> 14,
                           INT32_C(819787272), &unused_, FSEA_Q_STATUS_STATE);
    kf->x[1] = fsea_q_sat_(((int64_t)10995 * theta_m + (int64_t)335546 * x_s + INT64_C(512)) >> 10,
                           INT32_C(873326791), &unused_, FSEA_Q_STATUS_STATE);
    kf->x[2] = fsea_q_sat_(((int64_t)9970 * x_s + INT64_C(8192)) >> 14,
                           INT32_C(383010729), &unused_, FSEA_Q_STATUS_STATE);
    kf->x[3] = fsea_q_sat_(((int64_t)8279 * x_s + INT64_C(2097152)) >> 22,
                           INT32_C(441799385), &unused_, FSEA_Q_STATUS_STATE);
    kf->x[4] = fsea_q_sat_(((int64_t)11310 * x_s + INT64_C(8)) >> 4,
                           INT32_C(741081088), &unused_, FSEA_Q_STATUS_STATE);
    (void)unused_;
}

/* Update with the counts y[k], then predict with the inputs u[k]; returns the
 * estimate of F_ext at k in FSEA_Q_EST_LSB.
 * Fused: x[k+1|k] = x + (Ad - I) x + (Ad M) e + Bd u with e = y - C x. */
FSEA_Q_INLINE int32_t fsea_kfq_step(fsea_kfq_t *kf, int32_t tau_m, int32_t theta_m, int32_t x_s)
{
    const int32_t u0_ = fsea_q_sat_(tau_m, FSEA_Q_U_MAX_TAU_M, &kf->status, FSEA_Q_STATUS_INPUT);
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
#if !FSEA_Q_WIDE_MULTIPLY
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
    if (theta_m <= FSEA_Q_Y_MAX_THETA_M && theta_m >= -FSEA_Q_Y_MAX_THETA_M && x_s <= FSEA_Q_Y_MAX_X_S && x_s >= -FSEA_Q_Y_MAX_X_S) {
        int64_t cx_;
        {
#if FSEA_Q_WIDE_MULTIPLY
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
        e0_ = fsea_q_sat_((int64_t)theta_m * INT64_C(64) - cx_, INT32_C(771293884), &kf->status, FSEA_Q_STATUS_STATE);
        {
#if FSEA_Q_WIDE_MULTIPLY
            int64_t acc_ = INT64_C(65536);
            acc_ += (int64_t)-13351 * x0_;
            acc_ += (int64_t)102400 * x1_;
            cx_ = acc_ >> 17;
#else
            int64_t mid_ = 0, low_ = 0;
            int32_t hh_ = 0;
            int32_t hl_ = 0;
            hh_ += (int32_t)1 * x1_h_;
            hl_ += (int32_t)1 * x1_l_;
            mid_ -= (int32_t)13351 * x0_h_;
            mid_ += (int32_t)36864 * x1_h_;
            low_ -= 13351u * (uint32_t)x0_l_;
            low_ += 36864u * (uint32_t)x1_l_;
            cx_ = ((int64_t)hh_ * INT64_C(4294967296) + ((int64_t)hl_ + mid_) * INT64_C(65536) + low_ + INT64_C(65536)) >> 17;
#endif
        }
        e1_ = fsea_q_sat_((int64_t)x_s * INT64_C(256) - cx_, INT32_C(1034224663), &kf->status, FSEA_Q_STATUS_STATE);
    } else {
        kf->status |= FSEA_Q_STATUS_RANGE;   /* prediction only */
    }
    {
#if !FSEA_Q_WIDE_MULTIPLY
        const int32_t e0_h_ = e0_ >> 16;
        const int32_t e0_l_ = e0_ & 0xFFFF;
        const int32_t e1_h_ = e1_ >> 16;
        const int32_t e1_l_ = e1_ & 0xFFFF;
        const int32_t u0_h_ = u0_ >> 16;
        const int32_t u0_l_ = u0_ & 0xFFFF;
#endif
        {
#if FSEA_Q_WIDE_MULTIPLY
            int64_t acc_ = INT64_C(33554432);
            acc_ += (int64_t)174864534 * e0_;
            acc_ += (int64_t)-642487 * e1_;
            acc_ += (int64_t)10452581 * u0_;
            acc_ += (int64_t)-11966 * x0_;
            acc_ += (int64_t)91777 * x1_;
            acc_ += (int64_t)136785102 * x2_;
            acc_ += (int64_t)44547 * x3_;
            acc_ += (int64_t)36 * x4_;
            d0_ = acc_ >> 26;
#else
            int64_t mid_ = 0, low_ = 0;
            int32_t hh_ = 0;
            int32_t hl_ = 0;
            hh_ += (int32_t)2668 * e0_h_;
            hh_ -= (int32_t)9 * e1_h_;
            hh_ += (int32_t)159 * u0_h_;
            hh_ += (int32_t)1 * x1_h_;
            hh_ += (int32_t)2087 * x2_h_;
            hl_ += (int32_t)2668 * e0_l_;
            hl_ -= (int32_t)9 * e1_l_;
            hl_ += (int32_t)159 * u0_l_;
            hl_ += (int32_t)1 * x1_l_;
            hl_ += (int32_t)2087 * x2_l_;
            mid_ += (int32_t)14486 * e0_h_;
            mid_ -= (int32_t)52663 * e1_h_;
            mid_ += (int32_t)32357 * u0_h_;
            mid_ -= (int32_t)11966 * x0_h_;
            mid_ += (int32_t)26241 * x1_h_;
            mid_ += (int32_t)11470 * x2_h_;
            mid_ += (int32_t)44547 * x3_h_;
            mid_ += (int32_t)36 * x4_h_;
            low_ += 14486u * (uint32_t)e0_l_;
            low_ -= 52663u * (uint32_t)e1_l_;
            low_ += 32357u * (uint32_t)u0_l_;
            low_ -= 11966u * (uint32_t)x0_l_;
            low_ += 26241u * (uint32_t)x1_l_;
            low_ += 11470u * (uint32_t)x2_l_;
            low_ += 44547u * (uint32_t)x3_l_;
            low_ += 36u * (uint32_t)x4_l_;
            d0_ = ((int64_t)hh_ * INT64_C(4294967296) + ((int64_t)hl_ + mid_) * INT64_C(65536) + low_ + INT64_C(33554432)) >> 26;
#endif
        }
        {
#if FSEA_Q_WIDE_MULTIPLY
            int64_t acc_ = INT64_C(67108864);
            acc_ += (int64_t)22024912 * e0_;
            acc_ += (int64_t)166629875 * e1_;
            acc_ += (int64_t)2282 * u0_;
            acc_ += (int64_t)55997 * x0_;
            acc_ += (int64_t)-429491 * x1_;
            acc_ += (int64_t)54354 * x2_;
            acc_ += (int64_t)136607658 * x3_;
            acc_ += (int64_t)199140 * x4_;
            d1_ = acc_ >> 27;
#else
            int64_t mid_ = 0, low_ = 0;
            int32_t hh_ = 0;
            int32_t hl_ = 0;
            hh_ += (int32_t)336 * e0_h_;
            hh_ += (int32_t)2542 * e1_h_;
            hh_ -= (int32_t)6 * x1_h_;
            hh_ += (int32_t)2084 * x3_h_;
            hh_ += (int32_t)3 * x4_h_;
            hl_ += (int32_t)336 * e0_l_;
            hl_ += (int32_t)2542 * e1_l_;
            hl_ -= (int32_t)6 * x1_l_;
            hl_ += (int32_t)2084 * x3_l_;
            hl_ += (int32_t)3 * x4_l_;
            mid_ += (int32_t)4816 * e0_h_;
            mid_ += (int32_t)37363 * e1_h_;
            mid_ += (int32_t)2282 * u0_h_;
            mid_ += (int32_t)55997 * x0_h_;
            mid_ -= (int32_t)36275 * x1_h_;
            mid_ += (int32_t)54354 * x2_h_;
            mid_ += (int32_t)30634 * x3_h_;
            mid_ += (int32_t)2532 * x4_h_;
            low_ += 4816u * (uint32_t)e0_l_;
            low_ += 37363u * (uint32_t)e1_l_;
            low_ += 2282u * (uint32_t)u0_l_;
            low_ += 55997u * (uint32_t)x0_l_;
            low_ -= 36275u * (uint32_t)x1_l_;
            low_ += 54354u * (uint32_t)x2_l_;
            low_ += 30634u * (uint32_t)x3_l_;
            low_ += 2532u * (uint32_t)x4_l_;
            d1_ = ((int64_t)hh_ * INT64_C(4294967296) + ((int64_t)hl_ + mid_) * INT64_C(65536) + low_ + INT64_C(67108864)) >> 27;
#endif
        }
        {
#if FSEA_Q_WIDE_MULTIPLY
            int64_t acc_ = INT64_C(134217728);
            acc_ += (int64_t)178675966 * e0_;
            acc_ += (int64_t)-589925 * e1_;
            acc_ += (int64_t)40765137 * u0_;
            acc_ += (int64_t)-46635 * x0_;
            acc_ += (int64_t)357686 * x1_;
            acc_ += (int64_t)-2565987 * x2_;
            acc_ += (int64_t)234588 * x3_;
            acc_ += (int64_t)253 * x4_;
            d2_ = acc_ >> 28;
#else
            int64_t mid_ = 0, low_ = 0;
            int32_t hh_ = 0;
            int32_t hl_ = 0;
            hh_ += (int32_t)2726 * e0_h_;
            hh_ -= (int32_t)9 * e1_h_;
            hh_ += (int32_t)622 * u0_h_;
            hh_ += (int32_t)5 * x1_h_;
            hh_ -= (int32_t)39 * x2_h_;
            hh_ += (int32_t)3 * x3_h_;
            hl_ += (int32_t)2726 * e0_l_;
            hl_ -= (int32_t)9 * e1_l_;
            hl_ += (int32_t)622 * u0_l_;
            hl_ += (int32_t)5 * x1_l_;
            hl_ -= (int32_t)39 * x2_l_;
            hl_ += (int32_t)3 * x3_l_;
            mid_ += (int32_t)24830 * e0_h_;
            mid_ -= (int32_t)101 * e1_h_;
            mid_ += (int32_t)1745 * u0_h_;
            mid_ -= (int32_t)46635 * x0_h_;
            mid_ += (int32_t)30006 * x1_h_;
            mid_ -= (int32_t)10083 * x2_h_;
            mid_ += (int32_t)37980 * x3_h_;
            mid_ += (int32_t)253 * x4_h_;
            low_ += 24830u * (uint32_t)e0_l_;
            low_ -= 101u * (uint32_t)e1_l_;
            low_ += 1745u * (uint32_t)u0_l_;
            low_ -= 46635u * (uint32_t)x0_l_;
            low_ += 30006u * (uint32_t)x1_l_;
            low_ -= 10083u * (uint32_t)x2_l_;
            low_ += 37980u * (uint32_t)x3_l_;
            low_ += 253u * (uint32_t)x4_l_;
            d2_ = ((int64_t)hh_ * INT64_C(4294967296) + ((int64_t)hl_ + mid_) * INT64_C(65536) + low_ + INT64_C(134217728)) >> 28;
#endif
        }
        {
#if FSEA_Q_WIDE_MULTIPLY
            int64_t acc_ = INT64_C(134217728);
            acc_ += (int64_t)16976550 * e0_;
            acc_ += (int64_t)126006764 * e1_;
            acc_ += (int64_t)16199 * u0_;
            acc_ += (int64_t)218248 * x0_;
            acc_ += (int64_t)-1673946 * x1_;
            acc_ += (int64_t)286235 * x2_;
            acc_ += (int64_t)-3527079 * x3_;
            acc_ += (int64_t)776180 * x4_;
            d3_ = acc_ >> 28;
#else
            int64_t mid_ = 0, low_ = 0;
            int32_t hh_ = 0;
            int32_t hl_ = 0;
            hh_ += (int32_t)259 * e0_h_;
            hh_ += (int32_t)1922 * e1_h_;
            hh_ += (int32_t)3 * x0_h_;
            hh_ -= (int32_t)25 * x1_h_;
            hh_ += (int32_t)4 * x2_h_;
            hh_ -= (int32_t)53 * x3_h_;
            hh_ += (int32_t)11 * x4_h_;
            hl_ += (int32_t)259 * e0_l_;
            hl_ += (int32_t)1922 * e1_l_;
            hl_ += (int32_t)3 * x0_l_;
            hl_ -= (int32_t)25 * x1_l_;
            hl_ += (int32_t)4 * x2_l_;
            hl_ -= (int32_t)53 * x3_l_;
            hl_ += (int32_t)11 * x4_l_;
            mid_ += (int32_t)2726 * e0_h_;
            mid_ += (int32_t)46572 * e1_h_;
            mid_ += (int32_t)16199 * u0_h_;
            mid_ += (int32_t)21640 * x0_h_;
            mid_ -= (int32_t)35546 * x1_h_;
            mid_ += (int32_t)24091 * x2_h_;
            mid_ -= (int32_t)53671 * x3_h_;
            mid_ += (int32_t)55284 * x4_h_;
            low_ += 2726u * (uint32_t)e0_l_;
            low_ += 46572u * (uint32_t)e1_l_;
            low_ += 16199u * (uint32_t)u0_l_;
            low_ += 21640u * (uint32_t)x0_l_;
            low_ -= 35546u * (uint32_t)x1_l_;
            low_ += 24091u * (uint32_t)x2_l_;
            low_ -= 53671u * (uint32_t)x3_l_;
            low_ += 55284u * (uint32_t)x4_l_;
            d3_ = ((int64_t)hh_ * INT64_C(4294967296) + ((int64_t)hl_ + mid_) * INT64_C(65536) + low_ + INT64_C(134217728)) >> 28;
#endif
        }
        {
#if FSEA_Q_WIDE_MULTIPLY
            int64_t acc_ = INT64_C(1024);
            acc_ += (int64_t)8888 * e0_;
            acc_ += (int64_t)69090 * e1_;
            d4_ = acc_ >> 11;
#else
            int64_t mid_ = 0, low_ = 0;
            int32_t hh_ = 0;
            int32_t hl_ = 0;
            hh_ += (int32_t)1 * e1_h_;
            hl_ += (int32_t)1 * e1_l_;
            mid_ += (int32_t)8888 * e0_h_;
            mid_ += (int32_t)3554 * e1_h_;
            low_ += 8888u * (uint32_t)e0_l_;
            low_ += 3554u * (uint32_t)e1_l_;
            d4_ = ((int64_t)hh_ * INT64_C(4294967296) + ((int64_t)hl_ + mid_) * INT64_C(65536) + low_ + INT64_C(1024)) >> 11;
#endif
        }
    }
    kf->x[0] = fsea_q_sat_((int64_t)kf->x[0] + d0_, INT32_C(819787272), &kf->status, FSEA_Q_STATUS_STATE);
    kf->x[1] = fsea_q_sat_((int64_t)kf->x[1] + d1_, INT32_C(873326791), &kf->status, FSEA_Q_STATUS_STATE);
    kf->x[2] = fsea_q_sat_((int64_t)kf->x[2] + d2_, INT32_C(383010729), &kf->status, FSEA_Q_STATUS_STATE);
    kf->x[3] = fsea_q_sat_((int64_t)kf->x[3] + d3_, INT32_C(441799385), &kf->status, FSEA_Q_STATUS_STATE);
    kf->x[4] = fsea_q_sat_((int64_t)kf->x[4] + d4_, INT32_C(741081088), &kf->status, FSEA_Q_STATUS_STATE);
    return kf->x[4];  /* a random walk predicts itself: x[k+1|k] = x[k|k] */
}

#ifdef __cplusplus
}
#endif

#endif /* FSEA_OBSERVER_Q_H */
