/* arm_sea_observer_q.h: generated from templates/observer_q.h.j2 by rfsea-gen 0.1.0.
 * Do not edit: change the topology file and run `rfsea-gen generate arm_sea.toml`.
 *
 * Rotary SEA lifting an arm against gravity, with Coulomb friction on the motor
 * Topology file arm_sea.toml, sha256 38185cffdc1795296d7b5971f29b4940443144a32014f52a9d75bf01c5d574f3
 *
 * Integer-only Kalman filter: the steady-state filter of arm_sea_observer.h
 * in 32-bit integers with 64-bit sums, for cores without an FPU (Cortex-M0,
 * M0+, M3). No float or double anywhere in a function; the _LSB macros are
 * documentation and conversion constants only.
 *
 * Use:
 *   #include "arm_sea_observer_q.h"
 *   arm_sea_kfq_t kf;   arm_sea_kfq_init_from(&kf, theta_m, theta_l);   (or arm_sea_kfq_init(&kf): from zero)
 *   every sample, the inputs held over the period, then the measured counts:
 *     int32_t F = arm_sea_kfq_step(&kf, tau_m, theta_m, theta_l);
 *   F * ARM_SEA_Q_EST_LSB is the estimate of tau_ext [N*m].
 *
 * Units (one count of each is worth its _LSB, in SI):
 *   input tau_m: ARM_SEA_Q_U_LSB_TAU_M = 2^-17 N*m; full scale 4834.75176133642,
 *     saturated at +-ARM_SEA_Q_U_MAX_TAU_M = 633700582 counts (ARM_SEA_Q_STATUS_INPUT);
 *   measured theta_m: raw sensor counts, ARM_SEA_Q_Y_LSB_THETA_M = 0.0003834951969714103 rad;
 *     accepted while |counts| <= ARM_SEA_Q_Y_MAX_THETA_M = 2097152 (2^21.0);
 *   measured theta_l: raw sensor counts, ARM_SEA_Q_Y_LSB_THETA_L = 2.3968449810713143e-05 rad;
 *     accepted while |counts| <= ARM_SEA_Q_Y_MAX_THETA_L = 1048576 (2^20.0);
 *   estimate: ARM_SEA_Q_EST_LSB = 2^-16 N*m; saturated at +-ARM_SEA_Q_EST_MAX = 820067696
 *     (full scale 12513.239990234375 N*m).
 *
 * State formats (Q formats of the SI unit: x = X * LSB), from the l1 bound of
 * the filter x+ = Phi x + Ad M y + Bd u (Phi = Ad (I - M C)) with the counts
 * at their limits and the inputs at full scale; each
 * state saturates at its bound (ARM_SEA_Q_STATUS_STATE):
 *   x[0] theta_m [rad]: LSB 2^-19, |X| <= 764872513 (1458.8785419464111 rad)
 *   x[1] theta_l [rad]: LSB 2^-24, |X| <= 948801832 (56.55299615859985 rad)
 *   x[2] theta_m_dot [rad/s]: LSB 2^-10, |X| <= 686591527 (670499.5380859375 rad/s)
 *   x[3] theta_l_dot [rad/s]: LSB 2^-15, |X| <= 729473429 (22261.76235961914 rad/s)
 *   x[4] tau_ext [N*m]: LSB 2^-16, |X| <= 820067696 (12513.239990234375 N*m)
 * Innovations e = y - C x in theta_m counts / 128, theta_l counts / 256.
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
 * 6 are int64 (the largest is 2^41.1, below 2^62), so no signed
 * overflow can occur for any arguments (rfsea_gen.fixed.check_bounds). An
 * int64 row sums its products in int32 partials where their bounds allow
 * (one per shift, added once as two words) and folds the old state in:
 * 19 int64 additions, 38 two-product and 0 one-product terms a step.
 * Requires a compiler whose >> of a negative signed integer is arithmetic
 * (GCC, Clang, Arm Compiler, IAR: checked at compile time below).
 *
 * Faults (status flags, set until the next init or init_from; the same
 * values as the float header's):
 *   ARM_SEA_Q_STATUS_RANGE  a sample beyond its accepted counts: the correction is
 *                        skipped, the estimate is the prediction;
 *   ARM_SEA_Q_STATUS_INPUT  an input beyond its full scale: saturated;
 *   ARM_SEA_Q_STATUS_STATE  a state, innovation or the estimate saturated.
 * The result is always within +-ARM_SEA_Q_EST_MAX.
 *
 * Define ARM_SEA_Q_INLINE before the include for a compiler without C99 inline
 * (Keil ARMCC 5: __inline); it defaults to static inline. ARM_SEA_Q_WIDE_MULTIPLY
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
#ifndef ARM_SEA_OBSERVER_Q_H
#define ARM_SEA_OBSERVER_Q_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#ifndef ARM_SEA_Q_INLINE
#if defined(__cplusplus) || (defined(__STDC_VERSION__) && __STDC_VERSION__ >= 199901L)
#define ARM_SEA_Q_INLINE static inline
#else
#define ARM_SEA_Q_INLINE static __inline
#endif
#endif

/* 1: products as (int64_t)c * v, for cores with a 32 x 32 -> 64 multiply
 * (Cortex-M3/M4/M7: SMLAL; 64-bit hosts); 0: the split 16 x 16 -> 32 products
 * for a Cortex-M0/M0+ (no call to __aeabi_lmul). Both give the same bits. */
#ifndef ARM_SEA_Q_WIDE_MULTIPLY
#if defined(__ARM_ARCH_7M__) || defined(__ARM_ARCH_7EM__) || defined(__ARM_ARCH_8M_MAIN__) \
    || defined(__x86_64__) || defined(__aarch64__) || defined(_M_X64)
#define ARM_SEA_Q_WIDE_MULTIPLY 1
#else
#define ARM_SEA_Q_WIDE_MULTIPLY 0
#endif
#endif

/* the split and the rounding need an arithmetic >> of negative integers */
typedef char arm_sea_q_arithmetic_shift_[((-8) >> 1) == -4 ? 1 : -1];

#define ARM_SEA_Q_N_STATES 5
#define ARM_SEA_Q_STATUS_INPUT 2u
#define ARM_SEA_Q_STATUS_RANGE 4u
#define ARM_SEA_Q_STATUS_STATE 8u
#define ARM_SEA_Q_U_LSB_TAU_M 7.62939453125e-06  /* N*m per count */
#define ARM_SEA_Q_U_MAX_TAU_M INT32_C(633700582)
#define ARM_SEA_Q_Y_LSB_THETA_M 0.0003834951969714103  /* rad per count */
#define ARM_SEA_Q_Y_MAX_THETA_M INT32_C(2097152)
#define ARM_SEA_Q_Y_LSB_THETA_L 2.3968449810713143e-05  /* rad per count */
#define ARM_SEA_Q_Y_MAX_THETA_L INT32_C(1048576)
#define ARM_SEA_Q_EST_LSB 1.52587890625e-05  /* N*m per count */
#define ARM_SEA_Q_EST_MAX INT32_C(820067696)
#define ARM_SEA_Q_X_LSB_THETA_M 1.9073486328125e-06  /* rad per count */
#define ARM_SEA_Q_X_LSB_THETA_L 5.960464477539063e-08  /* rad per count */
#define ARM_SEA_Q_X_LSB_THETA_M_DOT 0.0009765625  /* rad/s per count */
#define ARM_SEA_Q_X_LSB_THETA_L_DOT 3.0517578125e-05  /* rad/s per count */
#define ARM_SEA_Q_X_LSB_TAU_EXT 1.52587890625e-05  /* N*m per count */

/* Between calls x holds x[k|k-1], each state in its LSB. */
typedef struct {
    int32_t x[5];
    uint_least8_t status;
} arm_sea_kfq_t;

/* v saturated at +-limit (limit > 0), with flag set in *status when it was beyond */
ARM_SEA_Q_INLINE int32_t arm_sea_q_sat_(int64_t v, int32_t limit, uint_least8_t *status,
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

ARM_SEA_Q_INLINE void arm_sea_kfq_init(arm_sea_kfq_t *kf)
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
ARM_SEA_Q_INLINE void arm_sea_kfq_init_from(arm_sea_kfq_t *kf, int32_t theta_m, int32_t theta_l)
{
    uint_least8_t unused_ = 0u;  /* the rest is within the bounds by construction */
    arm_sea_kfq_init(kf);
    if (!(theta_m <= ARM_SEA_Q_Y_MAX_THETA_M && theta_m >= -ARM_SEA_Q_Y_MAX_THETA_M && theta_l <= ARM_SEA_Q_Y_MAX_THETA_L && theta_l >= -ARM_SEA_Q_Y_MAX_THETA_L)) {
        kf->status = ARM_SEA_Q_STATUS_RANGE;
        return;
    }
    kf->x[0] = arm_sea_q_sat_(((int64_t)408803 * theta_m + (int64_t)9288 * theta_l + INT64_C(1024)) >> 11,
                           INT32_C(764872513), &unused_, ARM_SEA_Q_STATUS_STATE);
    kf->x[1] = arm_sea_q_sat_(((int64_t)94 * theta_m + (int64_t)210828419 * theta_l + INT64_C(262144)) >> 19,
                           INT32_C(948801832), &unused_, ARM_SEA_Q_STATUS_STATE);
    kf->x[2] = arm_sea_q_sat_(((int64_t)-9490 * theta_m + (int64_t)29657 * theta_l + INT64_C(2048)) >> 12,
                           INT32_C(686591527), &unused_, ARM_SEA_Q_STATUS_STATE);
    kf->x[3] = arm_sea_q_sat_(((int64_t)-14461 * theta_m + (int64_t)45192 * theta_l + INT64_C(524288)) >> 20,
                           INT32_C(729473429), &unused_, ARM_SEA_Q_STATUS_STATE);
    kf->x[4] = arm_sea_q_sat_(((int64_t)-9693 * theta_m + (int64_t)30883 * theta_l + INT64_C(32)) >> 6,
                           INT32_C(820067696), &unused_, ARM_SEA_Q_STATUS_STATE);
    (void)unused_;
}

/* Update with the counts y[k], then predict with the inputs u[k]; returns the
 * estimate of tau_ext at k in ARM_SEA_Q_EST_LSB.
 * Fused: x[k+1|k] = x + (Ad - I) x + (Ad M) e + Bd u with e = y - C x. */
ARM_SEA_Q_INLINE int32_t arm_sea_kfq_step(arm_sea_kfq_t *kf, int32_t tau_m, int32_t theta_m, int32_t theta_l)
{
    const int32_t u0_ = arm_sea_q_sat_(tau_m, ARM_SEA_Q_U_MAX_TAU_M, &kf->status, ARM_SEA_Q_STATUS_INPUT);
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
#if !ARM_SEA_Q_WIDE_MULTIPLY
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
    if (theta_m <= ARM_SEA_Q_Y_MAX_THETA_M && theta_m >= -ARM_SEA_Q_Y_MAX_THETA_M && theta_l <= ARM_SEA_Q_Y_MAX_THETA_L && theta_l >= -ARM_SEA_Q_Y_MAX_THETA_L) {
        int64_t cx_;
        {
#if ARM_SEA_Q_WIDE_MULTIPLY
            int32_t acc_ = INT32_C(1);
            acc_ += (int32_t)(((int64_t)41722 * x0_) >> 15);
            cx_ = acc_ >> 1;
#else
            int32_t acc_ = INT32_C(1);
            acc_ += (int32_t)41722 * x0_h_ * INT32_C(2) + (int32_t)((41722u * (uint32_t)x0_l_) >> 15);
            cx_ = acc_ >> 1;
#endif
        }
        e0_ = arm_sea_q_sat_((int64_t)theta_m * INT64_C(128) - cx_, INT32_C(755368422), &kf->status, ARM_SEA_Q_STATUS_STATE);
        {
#if ARM_SEA_Q_WIDE_MULTIPLY
            int32_t acc_ = INT32_C(1);
            acc_ += (int32_t)(((int64_t)41722 * x1_) >> 15);
            cx_ = acc_ >> 1;
#else
            int32_t acc_ = INT32_C(1);
            acc_ += (int32_t)41722 * x1_h_ * INT32_C(2) + (int32_t)((41722u * (uint32_t)x1_l_) >> 15);
            cx_ = acc_ >> 1;
#endif
        }
        e1_ = arm_sea_q_sat_((int64_t)theta_l * INT64_C(256) - cx_, INT32_C(872461463), &kf->status, ARM_SEA_Q_STATUS_STATE);
    } else {
        kf->status |= ARM_SEA_Q_STATUS_RANGE;   /* prediction only */
    }
    {
#if !ARM_SEA_Q_WIDE_MULTIPLY
        const int32_t e0_h_ = e0_ >> 16;
        const int32_t e0_l_ = e0_ & 0xFFFF;
        const int32_t e1_h_ = e1_ >> 16;
        const int32_t e1_l_ = e1_ & 0xFFFF;
        const int32_t u0_h_ = u0_ >> 16;
        const int32_t u0_l_ = u0_ & 0xFFFF;
#endif
        {
#if ARM_SEA_Q_WIDE_MULTIPLY
            int64_t acc_ = (int64_t)kf->x[0] * INT64_C(64) + INT64_C(32);
            acc_ += ((int64_t)48453 * e0_) >> 9;
            acc_ += ((int64_t)62651 * e1_) >> 17;
            acc_ += ((int64_t)62717 * u0_) >> 14;
            acc_ -= ((int64_t)60201 * x0_) >> 19;
            acc_ += ((int64_t)47032 * x1_) >> 18;
            acc_ += ((int64_t)57023 * x2_) >> 11;
            acc_ += ((int64_t)32983 * x3_) >> 20;
            acc_ += ((int64_t)42908 * x4_) >> 31;
            d0_ = acc_ >> 6;
#else
            int32_t p_ = 0, g2_ = 0, g5_ = 0, g6_ = 0, g7_ = 0;
            int64_t acc_;
            p_ += (int32_t)((48453u * (uint32_t)e0_l_) >> 9);
            p_ += ((int32_t)62651 * e1_h_ + (int32_t)((62651u * (uint32_t)e1_l_) >> 16)) >> 1;
            p_ += (int32_t)((62717u * (uint32_t)u0_l_) >> 14);
            p_ -= ((int32_t)60201 * x0_h_ + (int32_t)((60201u * (uint32_t)x0_l_) >> 16)) >> 3;
            p_ += ((int32_t)47032 * x1_h_ + (int32_t)((47032u * (uint32_t)x1_l_) >> 16)) >> 2;
            p_ += (int32_t)((57023u * (uint32_t)x2_l_) >> 11);
            p_ += ((int32_t)32983 * x3_h_ + (int32_t)((32983u * (uint32_t)x3_l_) >> 16)) >> 4;
            p_ += ((int32_t)42908 * x4_h_ + (int32_t)((42908u * (uint32_t)x4_l_) >> 16)) >> 15;
            g2_ += (int32_t)62717 * u0_h_;
            g5_ += (int32_t)57023 * x2_h_;
            g6_ += kf->x[0];
            g7_ += (int32_t)48453 * e0_h_;
            acc_ = INT64_C(32) + p_ + (int64_t)(g2_ >> 30) * INT64_C(4294967296) + (int64_t)((uint32_t)g2_ << 2) + (int64_t)(g5_ >> 27) * INT64_C(4294967296) + (int64_t)((uint32_t)g5_ << 5) + (int64_t)(g6_ >> 26) * INT64_C(4294967296) + (int64_t)((uint32_t)g6_ << 6) + (int64_t)(g7_ >> 25) * INT64_C(4294967296) + (int64_t)((uint32_t)g7_ << 7);
            d0_ = acc_ >> 6;
#endif
        }
        {
#if ARM_SEA_Q_WIDE_MULTIPLY
            int64_t acc_ = (int64_t)kf->x[1] * INT64_C(64) + INT64_C(32);
            acc_ += ((int64_t)38646 * e0_) >> 16;
            acc_ += ((int64_t)37603 * e1_) >> 9;
            acc_ += ((int64_t)42908 * u0_) >> 27;
            acc_ += ((int64_t)64391 * x0_) >> 21;
            acc_ -= ((int64_t)51293 * x1_) >> 20;
            acc_ += ((int64_t)40530 * x2_) >> 23;
            acc_ += ((int64_t)33542 * x3_) >> 10;
            acc_ += ((int64_t)42941 * x4_) >> 20;
            d1_ = acc_ >> 6;
#else
            int32_t p_ = 0, g6_ = 0, g7_ = 0;
            int64_t acc_;
            p_ += (int32_t)38646 * e0_h_ + (int32_t)((38646u * (uint32_t)e0_l_) >> 16);
            p_ += (int32_t)((37603u * (uint32_t)e1_l_) >> 9);
            p_ += ((int32_t)42908 * u0_h_ + (int32_t)((42908u * (uint32_t)u0_l_) >> 16)) >> 11;
            p_ += ((int32_t)64391 * x0_h_ + (int32_t)((64391u * (uint32_t)x0_l_) >> 16)) >> 5;
            p_ -= ((int32_t)51293 * x1_h_ + (int32_t)((51293u * (uint32_t)x1_l_) >> 16)) >> 4;
            p_ += ((int32_t)40530 * x2_h_ + (int32_t)((40530u * (uint32_t)x2_l_) >> 16)) >> 7;
            p_ += (int32_t)((33542u * (uint32_t)x3_l_) >> 10);
            p_ += ((int32_t)42941 * x4_h_ + (int32_t)((42941u * (uint32_t)x4_l_) >> 16)) >> 4;
            g6_ += kf->x[1];
            g6_ += (int32_t)33542 * x3_h_;
            g7_ += (int32_t)37603 * e1_h_;
            acc_ = INT64_C(32) + p_ + (int64_t)(g6_ >> 26) * INT64_C(4294967296) + (int64_t)((uint32_t)g6_ << 6) + (int64_t)(g7_ >> 25) * INT64_C(4294967296) + (int64_t)((uint32_t)g7_ << 7);
            d1_ = acc_ >> 6;
#endif
        }
        {
#if ARM_SEA_Q_WIDE_MULTIPLY
            int64_t acc_ = (int64_t)kf->x[2] * INT64_C(64) + INT64_C(32);
            acc_ += ((int64_t)47103 * e0_) >> 10;
            acc_ += ((int64_t)64947 * e1_) >> 16;
            acc_ += ((int64_t)58007 * u0_) >> 12;
            acc_ -= ((int64_t)55671 * x0_) >> 17;
            acc_ += ((int64_t)43493 * x1_) >> 16;
            acc_ -= ((int64_t)37397 * x2_) >> 11;
            acc_ += ((int64_t)47028 * x3_) >> 18;
            acc_ += ((int64_t)41229 * x4_) >> 28;
            d2_ = acc_ >> 6;
#else
            int32_t p_ = 0, g4_ = 0, g5_ = 0, g6_ = 0;
            int64_t acc_;
            p_ += (int32_t)((47103u * (uint32_t)e0_l_) >> 10);
            p_ += (int32_t)64947 * e1_h_ + (int32_t)((64947u * (uint32_t)e1_l_) >> 16);
            p_ += (int32_t)((58007u * (uint32_t)u0_l_) >> 12);
            p_ -= ((int32_t)55671 * x0_h_ + (int32_t)((55671u * (uint32_t)x0_l_) >> 16)) >> 1;
            p_ += (int32_t)43493 * x1_h_ + (int32_t)((43493u * (uint32_t)x1_l_) >> 16);
            p_ -= (int32_t)((37397u * (uint32_t)x2_l_) >> 11);
            p_ += ((int32_t)47028 * x3_h_ + (int32_t)((47028u * (uint32_t)x3_l_) >> 16)) >> 2;
            p_ += ((int32_t)41229 * x4_h_ + (int32_t)((41229u * (uint32_t)x4_l_) >> 16)) >> 12;
            g4_ += (int32_t)58007 * u0_h_;
            g5_ -= (int32_t)37397 * x2_h_;
            g6_ += kf->x[2];
            g6_ += (int32_t)47103 * e0_h_;
            acc_ = INT64_C(32) + p_ + (int64_t)(g4_ >> 28) * INT64_C(4294967296) + (int64_t)((uint32_t)g4_ << 4) + (int64_t)(g5_ >> 27) * INT64_C(4294967296) + (int64_t)((uint32_t)g5_ << 5) + (int64_t)(g6_ >> 26) * INT64_C(4294967296) + (int64_t)((uint32_t)g6_ << 6);
            d2_ = acc_ >> 6;
#endif
        }
        {
#if ARM_SEA_Q_WIDE_MULTIPLY
            int64_t acc_ = (int64_t)kf->x[3] * INT64_C(64) + INT64_C(32);
            acc_ += ((int64_t)51390 * e0_) >> 17;
            acc_ += ((int64_t)45280 * e1_) >> 10;
            acc_ += ((int64_t)41229 * u0_) >> 24;
            acc_ += ((int64_t)62852 * x0_) >> 19;
            acc_ -= ((int64_t)50067 * x1_) >> 18;
            acc_ += ((int64_t)57788 * x2_) >> 21;
            acc_ -= ((int64_t)34032 * x3_) >> 19;
            acc_ += ((int64_t)41927 * x4_) >> 18;
            d3_ = acc_ >> 6;
#else
            int32_t p_ = 0, g6_ = 0;
            int64_t acc_;
            p_ += ((int32_t)51390 * e0_h_ + (int32_t)((51390u * (uint32_t)e0_l_) >> 16)) >> 1;
            p_ += (int32_t)((45280u * (uint32_t)e1_l_) >> 10);
            p_ += ((int32_t)41229 * u0_h_ + (int32_t)((41229u * (uint32_t)u0_l_) >> 16)) >> 8;
            p_ += ((int32_t)62852 * x0_h_ + (int32_t)((62852u * (uint32_t)x0_l_) >> 16)) >> 3;
            p_ -= ((int32_t)50067 * x1_h_ + (int32_t)((50067u * (uint32_t)x1_l_) >> 16)) >> 2;
            p_ += ((int32_t)57788 * x2_h_ + (int32_t)((57788u * (uint32_t)x2_l_) >> 16)) >> 5;
            p_ -= ((int32_t)34032 * x3_h_ + (int32_t)((34032u * (uint32_t)x3_l_) >> 16)) >> 3;
            p_ += ((int32_t)41927 * x4_h_ + (int32_t)((41927u * (uint32_t)x4_l_) >> 16)) >> 2;
            g6_ += kf->x[3];
            g6_ += (int32_t)45280 * e1_h_;
            acc_ = INT64_C(32) + p_ + (int64_t)(g6_ >> 26) * INT64_C(4294967296) + (int64_t)((uint32_t)g6_ << 6);
            d3_ = acc_ >> 6;
#endif
        }
        {
#if ARM_SEA_Q_WIDE_MULTIPLY
            int64_t acc_ = (int64_t)kf->x[4] * INT64_C(64) + INT64_C(32);
            acc_ += ((int64_t)45079 * e0_) >> 17;
            acc_ += ((int64_t)44372 * e1_) >> 4;
            d4_ = acc_ >> 6;
#else
            int32_t p_ = 0, g6_ = 0, g12_ = 0;
            int64_t acc_;
            p_ += ((int32_t)45079 * e0_h_ + (int32_t)((45079u * (uint32_t)e0_l_) >> 16)) >> 1;
            p_ += (int32_t)((44372u * (uint32_t)e1_l_) >> 4);
            g6_ += kf->x[4];
            g12_ += (int32_t)44372 * e1_h_;
            acc_ = INT64_C(32) + p_ + (int64_t)(g6_ >> 26) * INT64_C(4294967296) + (int64_t)((uint32_t)g6_ << 6) + (int64_t)(g12_ >> 20) * INT64_C(4294967296) + (int64_t)((uint32_t)g12_ << 12);
            d4_ = acc_ >> 6;
#endif
        }
    }
    kf->x[0] = arm_sea_q_sat_(d0_, INT32_C(764872513), &kf->status, ARM_SEA_Q_STATUS_STATE);
    kf->x[1] = arm_sea_q_sat_(d1_, INT32_C(948801832), &kf->status, ARM_SEA_Q_STATUS_STATE);
    kf->x[2] = arm_sea_q_sat_(d2_, INT32_C(686591527), &kf->status, ARM_SEA_Q_STATUS_STATE);
    kf->x[3] = arm_sea_q_sat_(d3_, INT32_C(729473429), &kf->status, ARM_SEA_Q_STATUS_STATE);
    kf->x[4] = arm_sea_q_sat_(d4_, INT32_C(820067696), &kf->status, ARM_SEA_Q_STATUS_STATE);
    return kf->x[4];  /* a random walk predicts itself: x[k+1|k] = x[k|k] */
}

/* The integer EFO: the Q filters of arm_sea_observer.h's EFO in Q formats of
 * their signals' counts, xi[j * 2 + i] the i-th derivative of signal j's filtered
 * counts in counts / 2^gain (per s^i), saturated at its l1 bound
 * (ARM_SEA_Q_STATUS_STATE); the estimate in ARM_SEA_Q_EST_LSB, saturated at
 * ARM_SEA_Q_EST_MAX. Rows as the Kalman filter's, on the deviations from rest
 * xi - rest y (so rounding a coefficient cannot move a filter's DC gain):
 *   xi[0] theta_m: counts / 2^9, |xi| <= 1073741823, rest 512 y
 *   xi[1] theta_m': counts / 2^2, |xi| <= 777626745, rest 0 y
 *   xi[2] theta_l: counts / 2^10, |xi| <= 1073741823, rest 1024 y
 *   xi[3] theta_l': counts / 2^3, |xi| <= 777626745, rest 0 y
 * 0 int32 and 5 int64 accumulators (the largest 2^40.0), 22 int64 additions,
 * 14 two-product and 0 one-product terms a step. A sample beyond its accepted counts leaves
 * the filters as they are and returns the last estimate (ARM_SEA_Q_STATUS_RANGE). */
typedef struct {
    int32_t xi[4];
    int32_t estimate;
    uint_least8_t status;
} arm_sea_efoq_t;

ARM_SEA_Q_INLINE void arm_sea_efoq_init(arm_sea_efoq_t *efo)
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
ARM_SEA_Q_INLINE void arm_sea_efoq_init_from(arm_sea_efoq_t *efo, int32_t theta_m, int32_t theta_l)
{
    uint_least8_t unused_ = 0u;  /* the rest is within the bounds by construction */
    int64_t est_;
    arm_sea_efoq_init(efo);
    if (!(theta_m <= ARM_SEA_Q_Y_MAX_THETA_M && theta_m >= -ARM_SEA_Q_Y_MAX_THETA_M && theta_l <= ARM_SEA_Q_Y_MAX_THETA_L && theta_l >= -ARM_SEA_Q_Y_MAX_THETA_L)) {
        efo->status = ARM_SEA_Q_STATUS_RANGE;
        return;
    }
    efo->xi[0] = theta_m * INT32_C(512);
    efo->xi[2] = theta_l * INT32_C(1024);
    {
        const int32_t x0_ = 0;
        const int32_t x1_ = 0;
        const int32_t x2_ = 0;
        const int32_t x3_ = 0;
        const int32_t y0_ = theta_m;
        const int32_t y1_ = theta_l;
#if !ARM_SEA_Q_WIDE_MULTIPLY
        const int32_t x0_h_ = x0_ >> 16;
        const int32_t x0_l_ = x0_ & 0xFFFF;
        const int32_t x1_h_ = x1_ >> 16;
        const int32_t x1_l_ = x1_ & 0xFFFF;
        const int32_t x2_h_ = x2_ >> 16;
        const int32_t x2_l_ = x2_ & 0xFFFF;
        const int32_t x3_h_ = x3_ >> 16;
        const int32_t x3_l_ = x3_ & 0xFFFF;
        const int32_t y0_h_ = y0_ >> 16;
        const int32_t y0_l_ = y0_ & 0xFFFF;
        const int32_t y1_h_ = y1_ >> 16;
        const int32_t y1_l_ = y1_ & 0xFFFF;
#endif
        {
#if ARM_SEA_Q_WIDE_MULTIPLY
            int64_t acc_ = INT64_C(32);
            acc_ -= ((int64_t)38469 * x0_) >> 11;
            acc_ -= ((int64_t)34995 * x1_) >> 15;
            acc_ -= ((int64_t)62616 * x2_) >> 8;
            acc_ -= ((int64_t)36767 * x3_) >> 6;
            acc_ -= ((int64_t)38604 * y0_) >> 2;
            acc_ += ((int64_t)61502 * y1_) >> 1;
            est_ = acc_ >> 6;
#else
            int32_t p_ = 0, g1_ = 0, g5_ = 0, g8_ = 0, g10_ = 0, g14_ = 0, g15_ = 0;
            int64_t acc_;
            p_ -= (int32_t)((38469u * (uint32_t)x0_l_) >> 11);
            p_ -= (int32_t)((34995u * (uint32_t)x1_l_) >> 15);
            p_ -= (int32_t)((62616u * (uint32_t)x2_l_) >> 8);
            p_ -= (int32_t)((36767u * (uint32_t)x3_l_) >> 6);
            p_ -= (int32_t)((38604u * (uint32_t)y0_l_) >> 2);
            g1_ -= (int32_t)34995 * x1_h_;
            g5_ -= (int32_t)38469 * x0_h_;
            g8_ -= (int32_t)62616 * x2_h_;
            g10_ -= (int32_t)36767 * x3_h_;
            g14_ -= (int32_t)38604 * y0_h_;
            g15_ += (int32_t)61502 * y1_h_;
            acc_ = INT64_C(32) + p_ + (int64_t)(g1_ >> 31) * INT64_C(4294967296) + (int64_t)((uint32_t)g1_ << 1) + (int64_t)(g5_ >> 27) * INT64_C(4294967296) + (int64_t)((uint32_t)g5_ << 5) + (int64_t)(g8_ >> 24) * INT64_C(4294967296) + (int64_t)((uint32_t)g8_ << 8) + (int64_t)(g10_ >> 22) * INT64_C(4294967296) + (int64_t)((uint32_t)g10_ << 10) + (int64_t)(g14_ >> 18) * INT64_C(4294967296) + (int64_t)((uint32_t)g14_ << 14) + (int64_t)(g15_ >> 17) * INT64_C(4294967296) + (int64_t)((uint32_t)g15_ << 15);
            acc_ += (int32_t)((61502u * (uint32_t)y1_l_) >> 1);
            est_ = acc_ >> 6;
#endif
        }
    }
    efo->estimate = arm_sea_q_sat_(est_, ARM_SEA_Q_EST_MAX, &unused_, ARM_SEA_Q_STATUS_STATE);
    (void)unused_;
}

/* One sample: the estimate from the old filter states and the counts y[k] (as
 * the float EFO), then the new filter states; returns it in ARM_SEA_Q_EST_LSB. */
ARM_SEA_Q_INLINE int32_t arm_sea_efoq_step(arm_sea_efoq_t *efo, int32_t theta_m, int32_t theta_l)
{
    int64_t est_;
    int64_t d0_;
    int64_t d1_;
    int64_t d2_;
    int64_t d3_;
    if (!(theta_m <= ARM_SEA_Q_Y_MAX_THETA_M && theta_m >= -ARM_SEA_Q_Y_MAX_THETA_M && theta_l <= ARM_SEA_Q_Y_MAX_THETA_L && theta_l >= -ARM_SEA_Q_Y_MAX_THETA_L)) {
        efo->status |= ARM_SEA_Q_STATUS_RANGE;   /* the filters hold */
        return efo->estimate;
    }
    {
        const int32_t x0_ = efo->xi[0] - theta_m * INT32_C(512);
        const int32_t x1_ = efo->xi[1];
        const int32_t x2_ = efo->xi[2] - theta_l * INT32_C(1024);
        const int32_t x3_ = efo->xi[3];
        const int32_t y0_ = theta_m;
        const int32_t y1_ = theta_l;
#if !ARM_SEA_Q_WIDE_MULTIPLY
        const int32_t x0_h_ = x0_ >> 16;
        const int32_t x0_l_ = x0_ & 0xFFFF;
        const int32_t x1_h_ = x1_ >> 16;
        const int32_t x1_l_ = x1_ & 0xFFFF;
        const int32_t x2_h_ = x2_ >> 16;
        const int32_t x2_l_ = x2_ & 0xFFFF;
        const int32_t x3_h_ = x3_ >> 16;
        const int32_t x3_l_ = x3_ & 0xFFFF;
        const int32_t y0_h_ = y0_ >> 16;
        const int32_t y0_l_ = y0_ & 0xFFFF;
        const int32_t y1_h_ = y1_ >> 16;
        const int32_t y1_l_ = y1_ & 0xFFFF;
#endif
        {
#if ARM_SEA_Q_WIDE_MULTIPLY
            int64_t acc_ = INT64_C(32);
            acc_ -= ((int64_t)38469 * x0_) >> 11;
            acc_ -= ((int64_t)34995 * x1_) >> 15;
            acc_ -= ((int64_t)62616 * x2_) >> 8;
            acc_ -= ((int64_t)36767 * x3_) >> 6;
            acc_ -= ((int64_t)38604 * y0_) >> 2;
            acc_ += ((int64_t)61502 * y1_) >> 1;
            est_ = acc_ >> 6;
#else
            int32_t p_ = 0, g1_ = 0, g5_ = 0, g8_ = 0, g10_ = 0, g14_ = 0, g15_ = 0;
            int64_t acc_;
            p_ -= (int32_t)((38469u * (uint32_t)x0_l_) >> 11);
            p_ -= (int32_t)((34995u * (uint32_t)x1_l_) >> 15);
            p_ -= (int32_t)((62616u * (uint32_t)x2_l_) >> 8);
            p_ -= (int32_t)((36767u * (uint32_t)x3_l_) >> 6);
            p_ -= (int32_t)((38604u * (uint32_t)y0_l_) >> 2);
            g1_ -= (int32_t)34995 * x1_h_;
            g5_ -= (int32_t)38469 * x0_h_;
            g8_ -= (int32_t)62616 * x2_h_;
            g10_ -= (int32_t)36767 * x3_h_;
            g14_ -= (int32_t)38604 * y0_h_;
            g15_ += (int32_t)61502 * y1_h_;
            acc_ = INT64_C(32) + p_ + (int64_t)(g1_ >> 31) * INT64_C(4294967296) + (int64_t)((uint32_t)g1_ << 1) + (int64_t)(g5_ >> 27) * INT64_C(4294967296) + (int64_t)((uint32_t)g5_ << 5) + (int64_t)(g8_ >> 24) * INT64_C(4294967296) + (int64_t)((uint32_t)g8_ << 8) + (int64_t)(g10_ >> 22) * INT64_C(4294967296) + (int64_t)((uint32_t)g10_ << 10) + (int64_t)(g14_ >> 18) * INT64_C(4294967296) + (int64_t)((uint32_t)g14_ << 14) + (int64_t)(g15_ >> 17) * INT64_C(4294967296) + (int64_t)((uint32_t)g15_ << 15);
            acc_ += (int32_t)((61502u * (uint32_t)y1_l_) >> 1);
            est_ = acc_ >> 6;
#endif
        }
        {
#if ARM_SEA_Q_WIDE_MULTIPLY
            int64_t acc_ = (int64_t)efo->xi[0] * INT64_C(64) + INT64_C(32);
            acc_ -= ((int64_t)58634 * x0_) >> 17;
            acc_ += ((int64_t)59409 * x1_) >> 13;
            d0_ = acc_ >> 6;
#else
            int32_t p_ = 0, g3_ = 0, g6_ = 0;
            int64_t acc_;
            p_ -= ((int32_t)58634 * x0_h_ + (int32_t)((58634u * (uint32_t)x0_l_) >> 16)) >> 1;
            p_ += (int32_t)((59409u * (uint32_t)x1_l_) >> 13);
            g3_ += (int32_t)59409 * x1_h_;
            g6_ += efo->xi[0];
            acc_ = INT64_C(32) + p_ + (int64_t)(g3_ >> 29) * INT64_C(4294967296) + (int64_t)((uint32_t)g3_ << 3) + (int64_t)(g6_ >> 26) * INT64_C(4294967296) + (int64_t)((uint32_t)g6_ << 6);
            d0_ = acc_ >> 6;
#endif
        }
        {
#if ARM_SEA_Q_WIDE_MULTIPLY
            int64_t acc_ = (int64_t)efo->xi[1] * INT64_C(64) + INT64_C(32);
            acc_ -= ((int64_t)57260 * x0_) >> 13;
            acc_ -= ((int64_t)60157 * x1_) >> 12;
            d1_ = acc_ >> 6;
#else
            int32_t p_ = 0, g3_ = 0, g4_ = 0, g6_ = 0;
            int64_t acc_;
            p_ -= (int32_t)((57260u * (uint32_t)x0_l_) >> 13);
            p_ -= (int32_t)((60157u * (uint32_t)x1_l_) >> 12);
            g3_ -= (int32_t)57260 * x0_h_;
            g4_ -= (int32_t)60157 * x1_h_;
            g6_ += efo->xi[1];
            acc_ = INT64_C(32) + p_ + (int64_t)(g3_ >> 29) * INT64_C(4294967296) + (int64_t)((uint32_t)g3_ << 3) + (int64_t)(g4_ >> 28) * INT64_C(4294967296) + (int64_t)((uint32_t)g4_ << 4) + (int64_t)(g6_ >> 26) * INT64_C(4294967296) + (int64_t)((uint32_t)g6_ << 6);
            d1_ = acc_ >> 6;
#endif
        }
        {
#if ARM_SEA_Q_WIDE_MULTIPLY
            int64_t acc_ = (int64_t)efo->xi[2] * INT64_C(64) + INT64_C(32);
            acc_ -= ((int64_t)58634 * x2_) >> 17;
            acc_ += ((int64_t)59409 * x3_) >> 13;
            d2_ = acc_ >> 6;
#else
            int32_t p_ = 0, g3_ = 0, g6_ = 0;
            int64_t acc_;
            p_ -= ((int32_t)58634 * x2_h_ + (int32_t)((58634u * (uint32_t)x2_l_) >> 16)) >> 1;
            p_ += (int32_t)((59409u * (uint32_t)x3_l_) >> 13);
            g3_ += (int32_t)59409 * x3_h_;
            g6_ += efo->xi[2];
            acc_ = INT64_C(32) + p_ + (int64_t)(g3_ >> 29) * INT64_C(4294967296) + (int64_t)((uint32_t)g3_ << 3) + (int64_t)(g6_ >> 26) * INT64_C(4294967296) + (int64_t)((uint32_t)g6_ << 6);
            d2_ = acc_ >> 6;
#endif
        }
        {
#if ARM_SEA_Q_WIDE_MULTIPLY
            int64_t acc_ = (int64_t)efo->xi[3] * INT64_C(64) + INT64_C(32);
            acc_ -= ((int64_t)57260 * x2_) >> 13;
            acc_ -= ((int64_t)60157 * x3_) >> 12;
            d3_ = acc_ >> 6;
#else
            int32_t p_ = 0, g3_ = 0, g4_ = 0, g6_ = 0;
            int64_t acc_;
            p_ -= (int32_t)((57260u * (uint32_t)x2_l_) >> 13);
            p_ -= (int32_t)((60157u * (uint32_t)x3_l_) >> 12);
            g3_ -= (int32_t)57260 * x2_h_;
            g4_ -= (int32_t)60157 * x3_h_;
            g6_ += efo->xi[3];
            acc_ = INT64_C(32) + p_ + (int64_t)(g3_ >> 29) * INT64_C(4294967296) + (int64_t)((uint32_t)g3_ << 3) + (int64_t)(g4_ >> 28) * INT64_C(4294967296) + (int64_t)((uint32_t)g4_ << 4) + (int64_t)(g6_ >> 26) * INT64_C(4294967296) + (int64_t)((uint32_t)g6_ << 6);
            d3_ = acc_ >> 6;
#endif
        }
    }
    efo->xi[0] = arm_sea_q_sat_(d0_, INT32_C(1073741823), &efo->status, ARM_SEA_Q_STATUS_STATE);
    efo->xi[1] = arm_sea_q_sat_(d1_, INT32_C(777626745), &efo->status, ARM_SEA_Q_STATUS_STATE);
    efo->xi[2] = arm_sea_q_sat_(d2_, INT32_C(1073741823), &efo->status, ARM_SEA_Q_STATUS_STATE);
    efo->xi[3] = arm_sea_q_sat_(d3_, INT32_C(777626745), &efo->status, ARM_SEA_Q_STATUS_STATE);
    efo->estimate = arm_sea_q_sat_(est_, ARM_SEA_Q_EST_MAX, &efo->status, ARM_SEA_Q_STATUS_STATE);
    return efo->estimate;
}

#ifdef __cplusplus
}
#endif

#endif /* ARM_SEA_OBSERVER_Q_H */
