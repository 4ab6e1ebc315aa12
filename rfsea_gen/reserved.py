"""Names a topology may not take, because the generated code or its compilers use them.

A topology's names become identifiers of the generated C and Python: the
parameters of the generated functions, and parts of macro names built from
them (``<NAME>_X_<STATE>``). So they may not be:

- keywords of C (C89 to C23), C++ (C++98 to C++23), GNU C or Python;
- names the C library's common headers define (``NAN``, ``EDOM``, ``I``,
  ``int32_t``, ``sinf`` ...), nor macros compilers predefine on some
  platforms in GNU mode (``linux``, ``unix``, ``i386`` ...);
- names the templates emit where a topology name can meet them
  (:data:`TEMPLATE_NAMES`), or names the generator itself uses
  (:data:`GENERATED_NAMES`);
- the topology's own prefixed names (:func:`prefixed_names`).

The emitter owns :data:`TEMPLATE_NAMES`, :data:`PREFIXED` and
:data:`PREFIXED_FAMILIES`: tests/test_reserved.py renders every template
for the shipped topologies, collects the identifiers and fails with the
difference when they and these lists disagree. This module imports nothing,
so that :mod:`rfsea_gen.topology` can refuse such names without loading the
template machinery.
"""

__all__ = ["C_KEYWORDS", "PYTHON_KEYWORDS", "C_LIBRARY", "PLATFORM_MACROS",
           "TEMPLATE_NAMES", "GENERATED_NAMES", "PREFIXED", "PREFIXED_FAMILIES",
           "reserved_reason", "prefixed_names"]


def _words(text: str) -> frozenset:
    return frozenset(text.split())


#: Keywords and alternative tokens of C89 to C23 (the underscored ones are
#: refused anyway), C++98 to C++23 with the identifiers of special meaning
#: and the TS keywords, and GNU C's; plus names C gives a role (main).
C_KEYWORDS = _words("""
    auto break case char const continue default do double else enum extern float for
    goto if int long register return short signed sizeof static struct switch typedef
    union unsigned void volatile while
    inline restrict _Bool _Complex _Imaginary
    _Alignas _Alignof _Atomic _Generic _Noreturn _Static_assert _Thread_local
    alignas alignof bool constexpr false nullptr static_assert thread_local true typeof
    typeof_unqual _BitInt _Decimal32 _Decimal64 _Decimal128
    and and_eq asm bitand bitor catch char8_t char16_t char32_t class compl concept
    consteval constinit const_cast co_await co_return co_yield decltype delete
    dynamic_cast explicit export friend mutable namespace new noexcept not not_eq
    operator or or_eq private protected public reinterpret_cast requires static_cast
    template this throw try typeid typename using virtual wchar_t xor xor_eq
    final override import module atomic_cancel atomic_commit atomic_noexcept
    synchronized reflexpr transaction_safe transaction_safe_dynamic
    fortran main
""")

#: Python's keywords and soft keywords (3.11 to 3.13), written out so that the
#: rule does not change with the interpreter.
PYTHON_KEYWORDS = _words("""
    False None True and as assert async await break class continue def del elif else
    except finally for from global if import in is lambda nonlocal not or pass raise
    return try while with yield match case type
""")

# The C99 <math.h> and <complex.h> functions, each also with an f and an l suffix.
_MATH_FUNCTIONS = """
    acos asin atan atan2 cos sin tan acosh asinh atanh cosh sinh tanh exp exp2 expm1
    frexp ilogb ldexp log log10 log1p log2 logb modf scalbn scalbln cbrt fabs hypot
    pow sqrt erf erfc lgamma tgamma ceil floor nearbyint rint lrint llrint round lround
    llround trunc fmod remainder remquo copysign nan nextafter nexttoward fdim fmax
    fmin fma
    cabs cacos cacosh carg casin casinh catan catanh ccos ccosh cexp cimag clog conj
    cpow cproj creal csin csinh csqrt ctan ctanh
""".split()

#: What the C library's common headers define, so that firmware including
#: them beside the generated headers still compiles: the macros of glibc's
#: and newlib's math.h, errno.h, complex.h, stdint.h, stdbool.h, stddef.h,
#: limits.h, float.h, stdio.h, stdlib.h, assert.h, fenv.h, stdalign.h and
#: stdnoreturn.h in GNU mode (as gcc -dM -E lists them), their types, the
#: math functions and the common library functions.
C_LIBRARY = frozenset(f + s for f in _MATH_FUNCTIONS for s in ("", "f", "l")) | _words("""
    NULL offsetof errno assert NDEBUG noreturn complex imaginary I CMPLX CMPLXF CMPLXL
    NAN INFINITY HUGE_VAL HUGE_VALF HUGE_VALL MAXFLOAT FP_ILOGB0 FP_ILOGBNAN
    FP_INFINITE FP_NAN FP_NORMAL FP_SUBNORMAL FP_ZERO FP_FAST_FMA FP_FAST_FMAF
    FP_FAST_FMAL MATH_ERREXCEPT MATH_ERRNO math_errhandling signgam
    fpclassify isfinite isgreater isgreaterequal isinf isless islessequal
    islessgreater isnan isnormal isunordered signbit iszero issubnormal issignaling
    iscanonical float_t double_t
    M_E M_LOG2E M_LOG10E M_LN2 M_LN10 M_PI M_PI_2 M_PI_4 M_1_PI M_2_PI M_2_SQRTPI
    M_SQRT2 M_SQRT1_2 M_3PI_4 M_INVLN2 M_IVLN10 M_LN2HI M_LN2LO M_LOG2_E M_SQRT3
    M_SQRTPI M_TWOPI
    E2BIG EACCES EADDRINUSE EADDRNOTAVAIL EADV EAFNOSUPPORT EAGAIN EALREADY EBADE
    EBADF EBADFD EBADMSG EBADR EBADRQC EBADSLT EBFONT EBUSY ECANCELED ECHILD ECHRNG
    ECOMM ECONNABORTED ECONNREFUSED ECONNRESET EDEADLK EDEADLOCK EDESTADDRREQ EDOM
    EDOTDOT EDQUOT EEXIST EFAULT EFBIG EFTYPE EHOSTDOWN EHOSTUNREACH EHWPOISON EIDRM
    EILSEQ EINPROGRESS EINTR EINVAL EIO EISCONN EISDIR EISNAM EKEYEXPIRED
    EKEYREJECTED EKEYREVOKED EL2HLT EL2NSYNC EL3HLT EL3RST ELIBACC ELIBBAD ELIBEXEC
    ELIBMAX ELIBSCN ELNRNG ELOOP EMEDIUMTYPE EMFILE EMLINK EMSGSIZE EMULTIHOP
    ENAMETOOLONG ENAVAIL ENETDOWN ENETRESET ENETUNREACH ENFILE ENOANO ENOBUFS ENOCSI
    ENODATA ENODEV ENOENT ENOEXEC ENOKEY ENOLCK ENOLINK ENOMEDIUM ENOMEM ENOMSG
    ENONET ENOPKG ENOPROTOOPT ENOSPC ENOSR ENOSTR ENOSYS ENOTBLK ENOTCONN ENOTDIR
    ENOTEMPTY ENOTNAM ENOTRECOVERABLE ENOTSOCK ENOTSUP ENOTTY ENOTUNIQ ENXIO
    EOPNOTSUPP EOVERFLOW EOWNERDEAD EPERM EPFNOSUPPORT EPIPE EPROTO EPROTONOSUPPORT
    EPROTOTYPE ERANGE EREMCHG EREMOTE EREMOTEIO ERESTART ERFKILL EROFS ESHUTDOWN
    ESOCKTNOSUPPORT ESPIPE ESRCH ESRMNT ESTALE ESTRPIPE ETIME ETIMEDOUT ETOOMANYREFS
    ETXTBSY EUCLEAN EUNATCH EUSERS EWOULDBLOCK EXDEV EXFULL
    int8_t int16_t int32_t int64_t uint8_t uint16_t uint32_t uint64_t
    int_least8_t int_least16_t int_least32_t int_least64_t uint_least8_t
    uint_least16_t uint_least32_t uint_least64_t int_fast8_t int_fast16_t
    int_fast32_t int_fast64_t uint_fast8_t uint_fast16_t uint_fast32_t uint_fast64_t
    intptr_t uintptr_t intmax_t uintmax_t size_t ssize_t ptrdiff_t max_align_t
    wint_t mbstate_t sig_atomic_t FILE fpos_t div_t ldiv_t lldiv_t va_list jmp_buf
    fenv_t fexcept_t time_t clock_t quad physadr
    INT8_C INT16_C INT32_C INT64_C UINT8_C UINT16_C UINT32_C UINT64_C INTMAX_C UINTMAX_C
    INT8_MIN INT16_MIN INT32_MIN INT64_MIN INT8_MAX INT16_MAX INT32_MAX INT64_MAX
    UINT8_MAX UINT16_MAX UINT32_MAX UINT64_MAX INT_LEAST8_MIN INT_LEAST16_MIN
    INT_LEAST32_MIN INT_LEAST64_MIN INT_LEAST8_MAX INT_LEAST16_MAX INT_LEAST32_MAX
    INT_LEAST64_MAX UINT_LEAST8_MAX UINT_LEAST16_MAX UINT_LEAST32_MAX UINT_LEAST64_MAX
    INT_FAST8_MIN INT_FAST16_MIN INT_FAST32_MIN INT_FAST64_MIN INT_FAST8_MAX
    INT_FAST16_MAX INT_FAST32_MAX INT_FAST64_MAX UINT_FAST8_MAX UINT_FAST16_MAX
    UINT_FAST32_MAX UINT_FAST64_MAX INTPTR_MIN INTPTR_MAX UINTPTR_MAX INTMAX_MIN
    INTMAX_MAX UINTMAX_MAX PTRDIFF_MIN PTRDIFF_MAX SIG_ATOMIC_MIN SIG_ATOMIC_MAX
    SIZE_MAX WCHAR_MIN WCHAR_MAX WINT_MIN WINT_MAX
    CHAR_BIT CHAR_MAX CHAR_MIN SCHAR_MAX SCHAR_MIN UCHAR_MAX SHRT_MAX SHRT_MIN
    USHRT_MAX INT_MAX INT_MIN UINT_MAX LONG_MAX LONG_MIN ULONG_MAX LLONG_MAX LLONG_MIN
    ULLONG_MAX LONG_LONG_MAX LONG_LONG_MIN ULONG_LONG_MAX MB_LEN_MAX SSIZE_MAX
    PATH_MAX NAME_MAX LINE_MAX PIPE_BUF
    DBL_DECIMAL_DIG DBL_DIG DBL_EPSILON DBL_HAS_SUBNORM DBL_MANT_DIG DBL_MAX
    DBL_MAX_10_EXP DBL_MAX_EXP DBL_MIN DBL_MIN_10_EXP DBL_MIN_EXP DBL_TRUE_MIN
    DECIMAL_DIG FLT_DECIMAL_DIG FLT_DIG FLT_EPSILON FLT_EVAL_METHOD FLT_HAS_SUBNORM
    FLT_MANT_DIG FLT_MAX FLT_MAX_10_EXP FLT_MAX_EXP FLT_MIN FLT_MIN_10_EXP FLT_MIN_EXP
    FLT_RADIX FLT_ROUNDS FLT_TRUE_MIN LDBL_DECIMAL_DIG LDBL_DIG LDBL_EPSILON
    LDBL_HAS_SUBNORM LDBL_MANT_DIG LDBL_MAX LDBL_MAX_10_EXP LDBL_MAX_EXP LDBL_MIN
    LDBL_MIN_10_EXP LDBL_MIN_EXP LDBL_TRUE_MIN
    FE_ALL_EXCEPT FE_DFL_ENV FE_DIVBYZERO FE_DOWNWARD FE_INEXACT FE_INVALID
    FE_OVERFLOW FE_TONEAREST FE_TOWARDZERO FE_UNDERFLOW FE_UPWARD
    EOF BUFSIZ FILENAME_MAX FOPEN_MAX TMP_MAX SEEK_SET SEEK_CUR SEEK_END L_tmpnam
    L_ctermid P_tmpdir stdin stdout stderr EXIT_SUCCESS EXIT_FAILURE RAND_MAX
    MB_CUR_MAX BIG_ENDIAN LITTLE_ENDIAN PDP_ENDIAN BYTE_ORDER HAVE_INITFINI_ARRAY
    alloca setjmp longjmp va_start va_arg va_end va_copy
    abs labs llabs div ldiv lldiv atof atoi atol atoll strtod strtof strtold strtol
    strtoll strtoul strtoull rand srand calloc malloc realloc free aligned_alloc abort
    atexit exit quick_exit getenv system bsearch qsort
    printf fprintf sprintf snprintf vprintf vfprintf vsprintf vsnprintf scanf fscanf
    sscanf puts putchar putc fputc fputs getchar getc fgetc fgets fopen freopen fclose
    fflush fread fwrite fseek ftell rewind feof ferror clearerr perror remove rename
    tmpfile memcpy memmove memset memcmp memchr strlen strcpy strncpy strcat strncat
    strcmp strncmp strchr strrchr strstr strtok strerror
""")

#: Macros gcc predefines in GNU modes (-std=gnu11, the default) on some
#: targets, without an underscore: a parameter of that name becomes a number.
PLATFORM_MACROS = _words("""
    linux unix i386 i486 i586 i686 sun sparc mips vax ultrix hpux hppa hp9000 sgi
    m68k mc68000 mc68020 ns32000 pdp11 pyr sequent u3b u3b2 u3b5 u3b15 u3b20 MIPSEB
    MIPSEL R3000 R4000 host_mips mips64 powerpc PPC ppc WIN32 WIN64 WINNT MSDOS OS2
    AMIGA NeXT osf bsd4_4 BSD cris CRIS GNU_CRIS
""")

#: The identifiers the templates emit where a topology's name can meet them:
#: in C, file-scope names and those of the functions that take the
#: topology's names; in Python, module-level names, the builtins the module
#: uses and the names of the functions that take the topology's names. Names
#: refused by pattern (a leading or trailing underscore, a double
#: underscore), keywords and the topology's prefixed names are not listed.
#: Derived by tests/test_reserved.py from the rendered templates.
TEMPLATE_NAMES = _words("""
    AD BD C C_FORCE C_LOAD Controller EFO_AF EFO_BF EFO_BOUND EFO_G EFO_H EFO_REST
    EFO_STATIC ESTIMATED ExternalForceObserver F_r IMPEDANCES IMP_A IMP_B IMP_C IMP_D
    INPUTS KF_BOUND KF_REST KalmanFilter L LIMITS LOOP_A LOOP_B LOOP_C LOOP_D MEASURED
    OBSERVERS OMITTED REF_LIMIT REST_IMP REST_LOOP STATES STATUS_INPUT STATUS_INVALID STATUS_MEASUREMENT
    STATUS_RANGE STATUS_STATE TS ValueError abs all any ctl d efo estimate estimate_k
    flag gains inputs kf len logs max measured np range ref self status tau u v x xi y zc
    zi zip INT32_C INT64_C int32_t int64_t uint32_t uint_least8_t
    ArithmeticError EKF_BOUND EKF_P0 EKF_QD EKF_R EKF_STATES EKF_SUBSTEPS EKF_U0 EKF_X0
    ExtendedKalmanFilter U0 Y0 cov ekf enumerate held list math property
""")

#: Names the generator itself uses (expressions, the Laplace variable, the
#: generated classes' methods and attributes), refused since the first
#: release whether or not the templates emit them now.
GENERATED_NAMES = _words("""
    s t diff sin cos tan exp log sqrt pi np numpy math self x u y k A B C D L M K F TS
    real kf efo state init update predict step reset estimate
""")

#: What follows ``<name>_`` (functions, types) or ``<NAME>_`` (macros) in the
#: generated identifiers, as the templates spell it; compared ignoring case.
#: Those ending in an underscore are left out: no declared name ends in one.
PREFIXED = _words("""
    ctl_init ctl_rest_from ctl_step ctl_t efo_init efo_init_from efo_step efo_t kf_init
    kf_init_from kf_predict kf_step kf_t kf_update real
    kf_default_gains kf_gains_t kfg_init kfg_init_from kfg_predict kfg_step kfg_update
    CAT CONTROL_H CTL_HIGH_B_G CTL_HIGH_K_G CTL_HIGH_M_G CTL_IMPEDANCE CTL_LOW_B_G
    CTL_LOW_K_G CTL_LOW_M_G CTL_MIDDLE_B_G CTL_MIDDLE_K_G CTL_MIDDLE_M_G CTL_OPEN
    CTL_REF_LIMIT CTL_STATUS_INVALID CTL_STATUS_MODE CTL_STATUS_RANGE CTL_STATUS_STATE
    CTL_ZERO_FORCE FINITE INLINE KIND_double KIND_float LIT N_STATES OBSERVER_H REAL
    REAL_DEFINED STATUS_INPUT STATUS_MEASUREMENT STATUS_RANGE STATUS_STATE TS
    kfq_init kfq_init_from kfq_step kfq_t efoq_init efoq_init_from efoq_step efoq_t
    OBSERVER_Q_H Q_EST_LSB Q_EST_MAX Q_INLINE
    Q_N_STATES Q_STATUS_INPUT Q_STATUS_RANGE Q_STATUS_STATE Q_WIDE_MULTIPLY
    ekf_init ekf_predict ekf_step ekf_t ekf_update EKF_N_COVARIANCE EKF_N_STATES
""")

#: Macro families ``<NAME>_<FAMILY><DECLARED NAME, UPPER-CASED>``: the state
#: indices (X_THETA_M, X_THETA_M_DOT), the sensor limits (LIMIT_THETA_M), the
#: integer header's scales (Q_Y_LSB_THETA_M, Q_U_MAX_TAU_M, ...), and for a
#: nonlinear model the extended Kalman filter's state indices
#: (EKF_X_THETA_M) and its start (U0_TAU_M, Y0_THETA_M: the holding inputs
#: and the samples at the operating point).
PREFIXED_FAMILIES = ("X_", "LIMIT_", "Q_U_LSB_", "Q_U_MAX_", "Q_Y_LSB_", "Q_Y_MAX_",
                     "Q_X_LSB_", "EKF_X_", "U0_", "Y0_")

_REASONS = (
    (C_KEYWORDS, "a keyword or reserved name of C or C++"),
    (PYTHON_KEYWORDS, "a keyword of Python"),
    (C_LIBRARY, "defined by the C library's common headers"),
    (PLATFORM_MACROS, "a macro C compilers predefine on some platforms"),
    (TEMPLATE_NAMES, "used by the generated code"),
    (GENERATED_NAMES, "used by rfsea-gen"),
)


def reserved_reason(name: str) -> str | None:
    """Why ``name`` is reserved (a phrase), or None if it is not."""
    return next((why for names, why in _REASONS if name in names), None)


def prefixed_names(topology: str) -> frozenset:
    """The fixed identifiers the generated code builds from the topology's name
    (``<name>_kf_step``, ``<NAME>_TS``), as the templates spell them; the
    families of :data:`PREFIXED_FAMILIES` are built from the declared names."""
    return frozenset(f"{topology}_{s}" if s.islower() else f"{topology.upper()}_{s}"
                     for s in PREFIXED)
