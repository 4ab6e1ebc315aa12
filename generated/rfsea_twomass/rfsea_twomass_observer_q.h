/* rfsea_twomass_observer_q.h: generated from templates/observer_q.h.j2 by rfsea-gen 0.1.0.
 * Do not edit: change the topology file and run `rfsea-gen generate rfsea_twomass.toml`.
 *
 * Reaction-force-sensing SEA, two-mass model: massless housing on the spring
 * Topology file rfsea_twomass.toml, sha256 6aca33ba16b49692b87f2c9a2baf4111e2c5e8687954d3a33017a070a8117b24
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
 * v = vh 65536 + vl (vh = v >> 16, 0 <= vl < 65536). A coefficient is its
 * sign and magnitude; one below 2^16 multiplies both halves (16 x 16 -> 32
 * bits: one MULS each on a Cortex-M0, c vl unsigned), a larger one (< 2^28)
 * is split too (c = ch 65536 + cl: four such products); every product fits
 * 32 bits. The products
 * are summed in three int64 accumulators, recombined exactly, rounded half
 * up ((sum + 2^(s-1)) >> s) and saturated. The generator bounds every
 * accumulator from the saturation limits and the coefficients: the largest
 * is 2^57.6, below 2^62, so no signed overflow can occur for any
 * arguments (rfsea_gen.fixed.check_bounds). 9 short and 25 long products a step.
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
    unsigned int status;
} rfsea_twomass_kfq_t;

/* v saturated at +-limit (limit > 0), with flag set in *status when it was beyond */
RFSEA_TWOMASS_Q_INLINE int32_t rfsea_twomass_q_sat_(int64_t v, int32_t limit, unsigned int *status,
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
    unsigned int unused_ = 0u;  /* the rest is within the bounds by construction */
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
#endif
    if (theta_m <= RFSEA_TWOMASS_Q_Y_MAX_THETA_M && theta_m >= -RFSEA_TWOMASS_Q_Y_MAX_THETA_M && x_s <= RFSEA_TWOMASS_Q_Y_MAX_X_S && x_s >= -RFSEA_TWOMASS_Q_Y_MAX_X_S) {
        int64_t cx_;
        {
#if RFSEA_TWOMASS_Q_WIDE_MULTIPLY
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
        e0_ = rfsea_twomass_q_sat_((int64_t)theta_m * INT64_C(64) - cx_, INT32_C(771582662), &kf->status, RFSEA_TWOMASS_Q_STATUS_STATE);
        {
#if RFSEA_TWOMASS_Q_WIDE_MULTIPLY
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
            int64_t acc_ = INT64_C(33554432);
            acc_ += (int64_t)174856157 * e0_;
            acc_ += (int64_t)-739592 * e1_;
            acc_ += (int64_t)10452757 * u0_;
            acc_ += (int64_t)91824 * x1_;
            acc_ += (int64_t)136796715 * x2_;
            acc_ += (int64_t)15646 * x3_;
            acc_ += (int64_t)15 * x4_;
            d0_ = acc_ >> 26;
#else
            int64_t mid_ = 0, low_ = 0;
            int32_t hh_ = 0;
            int32_t hl_ = 0;
            hh_ += (int32_t)2668 * e0_h_;
            hh_ -= (int32_t)11 * e1_h_;
            hh_ += (int32_t)159 * u0_h_;
            hh_ += (int32_t)1 * x1_h_;
            hh_ += (int32_t)2087 * x2_h_;
            hl_ += (int32_t)2668 * e0_l_;
            hl_ -= (int32_t)11 * e1_l_;
            hl_ += (int32_t)159 * u0_l_;
            hl_ += (int32_t)1 * x1_l_;
            hl_ += (int32_t)2087 * x2_l_;
            mid_ += (int32_t)6109 * e0_h_;
            mid_ -= (int32_t)18696 * e1_h_;
            mid_ += (int32_t)32533 * u0_h_;
            mid_ += (int32_t)26288 * x1_h_;
            mid_ += (int32_t)23083 * x2_h_;
            mid_ += (int32_t)15646 * x3_h_;
            mid_ += (int32_t)15 * x4_h_;
            low_ += 6109u * (uint32_t)e0_l_;
            low_ -= 18696u * (uint32_t)e1_l_;
            low_ += 32533u * (uint32_t)u0_l_;
            low_ += 26288u * (uint32_t)x1_l_;
            low_ += 23083u * (uint32_t)x2_l_;
            low_ += 15646u * (uint32_t)x3_l_;
            low_ += 15u * (uint32_t)x4_l_;
            d0_ = ((int64_t)hh_ * INT64_C(4294967296) + ((int64_t)hl_ + mid_) * INT64_C(65536) + low_ + INT64_C(33554432)) >> 26;
#endif
        }
        {
#if RFSEA_TWOMASS_Q_WIDE_MULTIPLY
            int64_t acc_ = INT64_C(67108864);
            acc_ += (int64_t)-26471096 * e0_;
            acc_ += (int64_t)145035248 * e1_;
            acc_ += (int64_t)-2724705 * u0_;
            acc_ += (int64_t)-301880 * x1_;
            acc_ += (int64_t)-16356 * x2_;
            acc_ += (int64_t)68315544 * x3_;
            acc_ += (int64_t)128863 * x4_;
            d1_ = acc_ >> 27;
#else
            int64_t mid_ = 0, low_ = 0;
            int32_t hh_ = 0;
            int32_t hl_ = 0;
            hh_ -= (int32_t)403 * e0_h_;
            hh_ += (int32_t)2213 * e1_h_;
            hh_ -= (int32_t)41 * u0_h_;
            hh_ -= (int32_t)4 * x1_h_;
            hh_ += (int32_t)1042 * x3_h_;
            hh_ += (int32_t)1 * x4_h_;
            hl_ -= (int32_t)403 * e0_l_;
            hl_ += (int32_t)2213 * e1_l_;
            hl_ -= (int32_t)41 * u0_l_;
            hl_ -= (int32_t)4 * x1_l_;
            hl_ += (int32_t)1042 * x3_l_;
            hl_ += (int32_t)1 * x4_l_;
            mid_ -= (int32_t)60088 * e0_h_;
            mid_ += (int32_t)4080 * e1_h_;
            mid_ -= (int32_t)37729 * u0_h_;
            mid_ -= (int32_t)39736 * x1_h_;
            mid_ -= (int32_t)16356 * x2_h_;
            mid_ += (int32_t)27032 * x3_h_;
            mid_ += (int32_t)63327 * x4_h_;
            low_ -= 60088u * (uint32_t)e0_l_;
            low_ += 4080u * (uint32_t)e1_l_;
            low_ -= 37729u * (uint32_t)u0_l_;
            low_ -= 39736u * (uint32_t)x1_l_;
            low_ -= 16356u * (uint32_t)x2_l_;
            low_ += 27032u * (uint32_t)x3_l_;
            low_ += 63327u * (uint32_t)x4_l_;
            d1_ = ((int64_t)hh_ * INT64_C(4294967296) + ((int64_t)hl_ + mid_) * INT64_C(65536) + low_ + INT64_C(67108864)) >> 27;
#endif
        }
        {
#if RFSEA_TWOMASS_Q_WIDE_MULTIPLY
            int64_t acc_ = INT64_C(134217728);
            acc_ += (int64_t)178668868 * e0_;
            acc_ += (int64_t)-740020 * e1_;
            acc_ += (int64_t)40766166 * u0_;
            acc_ += (int64_t)357993 * x1_;
            acc_ += (int64_t)-2504837 * x2_;
            acc_ += (int64_t)91509 * x3_;
            acc_ += (int64_t)115 * x4_;
            d2_ = acc_ >> 28;
#else
            int64_t mid_ = 0, low_ = 0;
            int32_t hh_ = 0;
            int32_t hl_ = 0;
            hh_ += (int32_t)2726 * e0_h_;
            hh_ -= (int32_t)11 * e1_h_;
            hh_ += (int32_t)622 * u0_h_;
            hh_ += (int32_t)5 * x1_h_;
            hh_ -= (int32_t)38 * x2_h_;
            hh_ += (int32_t)1 * x3_h_;
            hl_ += (int32_t)2726 * e0_l_;
            hl_ -= (int32_t)11 * e1_l_;
            hl_ += (int32_t)622 * u0_l_;
            hl_ += (int32_t)5 * x1_l_;
            hl_ -= (int32_t)38 * x2_l_;
            hl_ += (int32_t)1 * x3_l_;
            mid_ += (int32_t)17732 * e0_h_;
            mid_ -= (int32_t)19124 * e1_h_;
            mid_ += (int32_t)2774 * u0_h_;
            mid_ += (int32_t)30313 * x1_h_;
            mid_ -= (int32_t)14469 * x2_h_;
            mid_ += (int32_t)25973 * x3_h_;
            mid_ += (int32_t)115 * x4_h_;
            low_ += 17732u * (uint32_t)e0_l_;
            low_ -= 19124u * (uint32_t)e1_l_;
            low_ += 2774u * (uint32_t)u0_l_;
            low_ += 30313u * (uint32_t)x1_l_;
            low_ -= 14469u * (uint32_t)x2_l_;
            low_ += 25973u * (uint32_t)x3_l_;
            low_ += 115u * (uint32_t)x4_l_;
            d2_ = ((int64_t)hh_ * INT64_C(4294967296) + ((int64_t)hl_ + mid_) * INT64_C(65536) + low_ + INT64_C(134217728)) >> 28;
#endif
        }
        {
#if RFSEA_TWOMASS_Q_WIDE_MULTIPLY
            int64_t acc_ = INT64_C(16777216);
            acc_ += (int64_t)-8371004 * e0_;
            acc_ += (int64_t)24507717 * e1_;
            acc_ += (int64_t)-2655694 * u0_;
            acc_ += (int64_t)-294192 * x1_;
            acc_ += (int64_t)-15914 * x2_;
            acc_ += (int64_t)-418853 * x3_;
            acc_ += (int64_t)125580 * x4_;
            d3_ = acc_ >> 25;
#else
            int64_t mid_ = 0, low_ = 0;
            int32_t hh_ = 0;
            int32_t hl_ = 0;
            hh_ -= (int32_t)127 * e0_h_;
            hh_ += (int32_t)373 * e1_h_;
            hh_ -= (int32_t)40 * u0_h_;
            hh_ -= (int32_t)4 * x1_h_;
            hh_ -= (int32_t)6 * x3_h_;
            hh_ += (int32_t)1 * x4_h_;
            hl_ -= (int32_t)127 * e0_l_;
            hl_ += (int32_t)373 * e1_l_;
            hl_ -= (int32_t)40 * u0_l_;
            hl_ -= (int32_t)4 * x1_l_;
            hl_ -= (int32_t)6 * x3_l_;
            hl_ += (int32_t)1 * x4_l_;
            mid_ -= (int32_t)47932 * e0_h_;
            mid_ += (int32_t)62789 * e1_h_;
            mid_ -= (int32_t)34254 * u0_h_;
            mid_ -= (int32_t)32048 * x1_h_;
            mid_ -= (int32_t)15914 * x2_h_;
            mid_ -= (int32_t)25637 * x3_h_;
            mid_ += (int32_t)60044 * x4_h_;
            low_ -= 47932u * (uint32_t)e0_l_;
            low_ += 62789u * (uint32_t)e1_l_;
            low_ -= 34254u * (uint32_t)u0_l_;
            low_ -= 32048u * (uint32_t)x1_l_;
            low_ -= 15914u * (uint32_t)x2_l_;
            low_ -= 25637u * (uint32_t)x3_l_;
            low_ += 60044u * (uint32_t)x4_l_;
            d3_ = ((int64_t)hh_ * INT64_C(4294967296) + ((int64_t)hl_ + mid_) * INT64_C(65536) + low_ + INT64_C(16777216)) >> 25;
#endif
        }
        {
#if RFSEA_TWOMASS_Q_WIDE_MULTIPLY
            int64_t acc_ = INT64_C(1024);
            acc_ += (int64_t)9565 * e0_;
            acc_ += (int64_t)73900 * e1_;
            d4_ = acc_ >> 11;
#else
            int64_t mid_ = 0, low_ = 0;
            int32_t hh_ = 0;
            int32_t hl_ = 0;
            hh_ += (int32_t)1 * e1_h_;
            hl_ += (int32_t)1 * e1_l_;
            mid_ += (int32_t)9565 * e0_h_;
            mid_ += (int32_t)8364 * e1_h_;
            low_ += 9565u * (uint32_t)e0_l_;
            low_ += 8364u * (uint32_t)e1_l_;
            d4_ = ((int64_t)hh_ * INT64_C(4294967296) + ((int64_t)hl_ + mid_) * INT64_C(65536) + low_ + INT64_C(1024)) >> 11;
#endif
        }
    }
    kf->x[0] = rfsea_twomass_q_sat_((int64_t)kf->x[0] + d0_, INT32_C(820158871), &kf->status, RFSEA_TWOMASS_Q_STATUS_STATE);
    kf->x[1] = rfsea_twomass_q_sat_((int64_t)kf->x[1] + d1_, INT32_C(896005299), &kf->status, RFSEA_TWOMASS_Q_STATUS_STATE);
    kf->x[2] = rfsea_twomass_q_sat_((int64_t)kf->x[2] + d2_, INT32_C(383111352), &kf->status, RFSEA_TWOMASS_Q_STATUS_STATE);
    kf->x[3] = rfsea_twomass_q_sat_((int64_t)kf->x[3] + d3_, INT32_C(912583209), &kf->status, RFSEA_TWOMASS_Q_STATUS_STATE);
    kf->x[4] = rfsea_twomass_q_sat_((int64_t)kf->x[4] + d4_, INT32_C(741081088), &kf->status, RFSEA_TWOMASS_Q_STATUS_STATE);
    return kf->x[4];  /* a random walk predicts itself: x[k+1|k] = x[k|k] */
}

#ifdef __cplusplus
}
#endif

#endif /* RFSEA_TWOMASS_OBSERVER_Q_H */
