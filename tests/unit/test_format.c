/*
 * test_format.c - dmc_vformat (c/common/format.c) against the C library's
 * vsnprintf (glibc): the same bytes and the same return value for every
 * conversion, flag, width and precision it supports, over boundary and
 * random values (integers of every length, strings, pointers, doubles from
 * subnormals to DBL_MAX with powers of ten and halfway cases), the
 * truncation to every buffer size, the formats the library's dmc_fail
 * calls use, and dmc_fail, dmc_format and dmc_copy_string themselves.
 */
#include "testutil.h"

#include "internal.h"

#include <float.h>
#include <limits.h>
#include <wchar.h>

#define OUT_SIZE 8192

static uint64_t rng = 0x2545f4914f6cdd1dull;
static uint64_t next64(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return rng;
}
static unsigned below(unsigned n)
{
    return (unsigned)(next64() % n);
}

static long checks, failures;

/* Compares dmc_vformat with vsnprintf for one format and its arguments:
 * the full output, then one random buffer size (truncation). */
static void check(const char *fmt, ...)
{
    static char want[OUT_SIZE], got[OUT_SIZE];
    va_list ap, a1, a2;
    int nw, ng;
    size_t size = OUT_SIZE;
    int round;
    va_start(ap, fmt);
    for (round = 0; round < 2; round++) {
        memset(want, 'W', sizeof want);
        memset(got, 'G', sizeof got);
        va_copy(a1, ap);
        va_copy(a2, ap);
        nw = vsnprintf(want, size, fmt, a1);
        ng = dmc_vformat(got, size, fmt, a2);
        va_end(a1);
        va_end(a2);
        checks++;
        if (nw != ng || (size && memcmp(want, got, size < (size_t)nw + 1 ? size : (size_t)nw + 1)) ||
            (size < OUT_SIZE && got[size] != 'G')) {
            if (failures++ < 20)
                print_message("format \"%s\" (size %zu): vsnprintf %d \"%.300s\", dmc_vformat %d \"%.300s\"\n", fmt, size,
                              nw, size ? want : "", ng, size ? got : "");
            break;
        }
        if (nw < 0 || nw >= OUT_SIZE)
            break;
        size = below((unsigned)nw + 2);
    }
    va_end(ap);
}

static void expect_no_failures(void)
{
    long bad = failures;
    print_message("%ld comparisons, %ld different\n", checks, failures);
    failures = checks = 0;
    assert_int_equal(bad, 0);
}

/* A conversion spec: random flags from `flags`, then width, precision,
 * length and conversion. width or prec < 0: none; prec -2: "." alone. */
static void make_spec(char *buf, const char *flags, int width, int prec, const char *len, char conv)
{
    char *p = buf;
    size_t i, nf = strlen(flags);
    *p++ = '%';
    for (i = 0; i < nf; i++)
        if (below(3) == 0)
            *p++ = flags[below((unsigned)nf)];
    if (width >= 0)
        p += sprintf(p, "%d", width);
    if (prec == -2)
        *p++ = '.';
    else if (prec >= 0)
        p += sprintf(p, ".%d", prec);
    p += sprintf(p, "%s%c", len, conv);
}

static int random_width(void)
{
    switch (below(4)) {
    case 0: return -1;
    case 1: return (int)below(4);
    case 2: return (int)below(30);
    default: return (int)below(70);
    }
}

static int random_prec(void)
{
    switch (below(6)) {
    case 0: case 1: return -1;
    case 2: return -2;
    case 3: return (int)below(4);
    case 4: return (int)below(25);
    default: return (int)below(60);
    }
}

/* ---- integers ---------------------------------------------------------------------------- */

static const char *const int_lens[] = {"hh", "h", "", "l", "ll", "z", "j", "t", "L", "q"};
#if defined(__SANITIZE_ADDRESS__)
/* ASan's vsnprintf interceptor reads the argument of %Ld and %qd as an int */
#define N_LENS (sizeof int_lens / sizeof *int_lens - 2)
#else
#define N_LENS (sizeof int_lens / sizeof *int_lens)
#endif

static void check_int(const char *fmt, unsigned len, uint64_t v)
{
    switch (len) {
    case 0: case 1: case 2: check(fmt, (int)v); break;
    case 3: check(fmt, (long)v); break;
    case 4: case 8: case 9: check(fmt, (long long)v); break;
    case 5: check(fmt, (size_t)v); break;
    case 6: check(fmt, (intmax_t)v); break;
    default: check(fmt, (ptrdiff_t)v); break;
    }
}

static uint64_t random_int(void)
{
    static const uint64_t edge[] = {0, 1, 2, 7, 8, 9, 10, 15, 16, 99, 100, 127, 128, 255, 256, 32767, 32768, 65535,
                                    65536, 0x7fffffff, 0x80000000u, 0xffffffffu, 0x100000000ull,
                                    0x7fffffffffffffffull, 0x8000000000000000ull, 0xffffffffffffffffull,
                                    0xfffffffffffffffeull, 999999999, 1000000000, 4294967295u,
                                    10000000000000000000ull, 18446744073709551615ull};
    uint64_t v = next64();
    switch (below(6)) {
    case 0: return edge[below(sizeof edge / sizeof *edge)];
    case 1: return (uint64_t)0 - edge[below(sizeof edge / sizeof *edge)];
    case 2: { /* a power of two or ten, give or take one */
        uint64_t p = below(2) ? (uint64_t)1 << below(64) : 1;
        unsigned k;
        if (p == 1)
            for (k = below(20); k; k--)
                p *= 10;
        return p + (uint64_t)(int)below(3) - 1;
    }
    case 3: return v & (((uint64_t)1 << below(64)) - 1);
    case 4: return (uint64_t)((int64_t)(v << (v % 64)) >> (v % 64));
    default: return v;
    }
}

static void test_integers(void **state)
{
    static const char convs[] = "diuoxX";
    char fmt[64];
    unsigned i, c, l;
    (void)state;
    /* every length, conversion and flag alone or paired, at the edges */
    for (c = 0; convs[c]; c++)
        for (l = 0; l < N_LENS; l++)
            for (i = 0; i < 300; i++) {
                make_spec(fmt, "-+ #0", random_width(), random_prec(), int_lens[l], convs[c]);
                check_int(fmt, l, random_int());
            }
    /* random combinations */
    for (i = 0; i < 150000; i++) {
        c = below(6);
        l = below(N_LENS);
        make_spec(fmt, "-+ #0", random_width(), random_prec(), int_lens[l], convs[c]);
        check_int(fmt, l, random_int());
    }
    /* precision 0 and the value 0, %#o and %#x of 0 */
    for (c = 0; convs[c]; c++) {
        const char *fl[] = {"", "#", "+", " ", "-", "0", "#0", "-#", "+ ", "0-"};
        for (i = 0; i < sizeof fl / sizeof *fl; i++) {
            const char *pr[] = {"", ".", ".0", ".1", ".2"};
            unsigned k;
            for (k = 0; k < 5; k++) {
                int w;
                for (w = -1; w < 4; w++) {
                    char ws[8] = "";
                    if (w >= 0)
                        sprintf(ws, "%d", w);
                    sprintf(fmt, "[%%%s%s%s%c]", fl[i], ws, pr[k], convs[c]);
                    check(fmt, 0);
                    check(fmt, 1);
                    check(fmt, -1);
                    check(fmt, 8);
                }
            }
        }
    }
    /* '*' for width and precision, negative ones too */
    for (i = 0; i < 20000; i++) {
        int w = (int)below(60) - 30, p = (int)below(50) - 10;
        static const char *const star[] = {"%*d", "%.*d", "%*.*d", "%-*.*x", "%0*d", "%0*.*u", "%#*.*o", "%+*i"};
        unsigned k = below(8);
        int v = (int)random_int();
        if (k == 0 || k == 4 || k == 7)
            check(star[k], w, v);
        else if (k == 1)
            check(star[k], p, v);
        else
            check(star[k], w, p, v);
    }
    check("%d %i %u %x %X %o", INT_MIN, INT_MAX, UINT_MAX, UINT_MAX, 0xabcdefu, UINT_MAX);
    check("%lld %llu %llx %lld", LLONG_MIN, ULLONG_MAX, ULLONG_MAX, LLONG_MAX);
    check("%zu %zd %zx %td %tu %jd %ju", SIZE_MAX, (size_t)-5, SIZE_MAX, (ptrdiff_t)-7, (ptrdiff_t)-7, INTMAX_MIN,
          UINTMAX_MAX);
    check("%hhd %hhu %hd %hu %hhx", 300, 300, 70000, 70000, -1);
    expect_no_failures();
}

/* dmc_vformat with a format the compiler must not check */
static int dmc_vformat_end(char *out, size_t size, const char *fmt, ...)
{
    va_list ap;
    int n;
    va_start(ap, fmt);
    n = dmc_vformat(out, size, fmt, ap);
    va_end(ap);
    return n;
}

/* ---- characters, strings, pointers, %%, unknown conversions ------------------------------ */

static void test_chars_strings_pointers(void **state)
{
    static const char *const strs[] = {"", "a", "ab", "abc", "hello", "hello, world", "(null)", "%s %d",
                                       "a much longer string than the widths the test uses, longer than seventy",
                                       "tab\tnewline\n", "\xff\x80\x01"};
    static const char tag[4] = {'S', 'E', 'G', 'M'}; /* not terminated: %.4s must read 4 bytes at most */
    char fmt[64];
    unsigned i;
    int c;
    (void)state;
    for (c = -300; c < 300; c++) {
        check("[%c]", c);
        check("[%5c][%-3c][%05c][%1c][%.0c]", c, c, c, c, c);
    }
    for (i = 0; i < 30000; i++) {
        const char *s = below(12) == 0 ? NULL : strs[below(sizeof strs / sizeof *strs)];
        make_spec(fmt, "-0 +#", random_width(), random_prec(), "", 's');
        check(fmt, s);
        make_spec(fmt, "-0", random_width(), -1, "", 'c');
        check(fmt, (int)below(256));
    }
    for (i = 0; i <= 8; i++) {
        sprintf(fmt, "[%%.%us]", i);
        check(fmt, "SEGMENT");
        sprintf(fmt, "[%%-6.%us]", i);
        check(fmt, "SEGMENT");
        check("[%.*s] [%*.*s]", (int)i, "SEGMENT", (int)i - 4, (int)i, "SEGMENT");
    }
    /* (not through check: ASan's vsnprintf interceptor reads one byte past
     * a precision that ends the array; dmc_vformat must not) */
    {
        char b[64];
        assert_int_equal(dmc_format(b, sizeof b, "[%.4s] [%.*s] [%-6.4s] [%6.3s]", tag, 4, tag, tag, tag), 31);
        assert_string_equal(b, "[SEGM] [SEGM] [SEGM  ] [   SEG]");
    }
    check("[%s] [%.3s] [%10s] [%-10s|] [%.6s] [%.5s] [%8.2s]", (char *)NULL, (char *)NULL, (char *)NULL,
          (char *)NULL, (char *)NULL, (char *)NULL, (char *)NULL);
    check("[%lc] [%5lc] [%-3lc] [%ls] [%.2ls] [%8ls] [%-8.3ls]", (wint_t)'a', (wint_t)'b', (wint_t)'c', L"wide",
          L"wide", L"wide", L"wide");
    /* pointers */
    for (i = 0; i < 20000; i++) {
        uintptr_t v = (uintptr_t)random_int();
        make_spec(fmt, "-0 +#", random_width(), below(3) ? -1 : random_prec(), "", 'p');
        check(fmt, below(10) == 0 ? NULL : (void *)v);
    }
    check("[%p] [%10p] [%-10p] [%.3p] [%+p] [% p] [%020p] [%.20p]", NULL, NULL, NULL, NULL, (void *)0x1234,
          (void *)0x1234, (void *)0x1234, (void *)0x1234);
    /* %% ignores everything around it; unknown conversions come back as glibc writes them */
    check("100%% [%5%] [%-5%] [%05.2%] [%%%d%%]", 7);
    check("[%y] [%5y] [%-#5.3hy] [%+ 0y] [%-05y] [%.y] [%.0y] [%'] [%!] [%k%d]", 3);
    check("[%*y] [%.*y] [%-*y]", 4, 2, -6);
    check("%s: unknown format (expected .pc2, .mdd, a %%d pattern)", "x");
    /* a conversion cut short by the end of the format: glibc fails (-1), dmc_vformat writes it back */
    {
        char b[32];
        assert_int_equal(dmc_format(b, sizeof b, "%s", "x"), 1);
        assert_int_equal(dmc_vformat_end(b, sizeof b, "trailing %"), 10);
        assert_string_equal(b, "trailing %");
        assert_int_equal(dmc_vformat_end(b, sizeof b, "trailing %-5"), 12);
        assert_string_equal(b, "trailing %-5");
        assert_int_equal(dmc_vformat_end(b, sizeof b, "trailing %5."), 13);
        assert_string_equal(b, "trailing %5.0");
    }
    expect_no_failures();
}

/* ---- doubles --------------------------------------------------------------------------- */

static double from_bits(uint64_t b)
{
    double d;
    memcpy(&d, &b, sizeof d);
    return d;
}

static double random_double(void)
{
    uint64_t v = next64();
    switch (below(12)) {
    case 0: return from_bits(v); /* anything, NaNs and infinities included */
    case 1: return from_bits(v & 0x800fffffffffffffull); /* subnormal */
    case 2: { /* a power of ten, or next to one */
        char s[16];
        double d;
        sprintf(s, "1e%d", (int)below(633) - 324);
        d = strtod(s, NULL);
        return below(3) == 0 ? d : nextafter(d, below(2) ? 0.0 : INFINITY);
    }
    case 3: { /* halfway: an integer over a power of two has a short expansion ending in 5 */
        double d = ldexp((double)(v & ((1u << below(30)) | 1)), -(int)below(20));
        return below(2) ? d : -d;
    }
    case 4: return (double)(int64_t)(v >> below(64)) + 0.5;
    case 5: { /* where %g switches style, and where rounding carries: 9.995, 99999.95, ... */
        char s[40];
        unsigned n = 1 + below(17), k;
        char *p = s;
        *p++ = '9';
        *p++ = '.';
        for (k = 1; k < n; k++)
            *p++ = '9';
        sprintf(p, "%ce%d", below(2) ? '5' : '4', (int)below(40) - 20);
        return nextafter(strtod(s, NULL), below(3) == 0 ? 0.0 : below(2) ? INFINITY : strtod(s, NULL));
    }
    case 6: return (double)(v >> 11) * (below(2) ? 1.0 : 1e-5);
    case 7: return ldexp(1.0, (int)below(2098) - 1074);
    case 8: { /* a random decimal of few digits: exact ties happen only for short binary, rounding is the test */
        char s[40];
        sprintf(s, "%u.%0*ue%d", below(1000), 1 + (int)below(6), below(1000000), (int)below(20) - 10);
        return strtod(s, NULL);
    }
    case 9: {
        static const double edge[] = {0.0, -0.0, 1.0, -1.0, 0.5, 1.5, 2.5, -2.5, 0.125, 0.375, 1e-5, 1e-4, 9.5,
                                      99.5, 999999.5, 1e6, 1e15, 1e16, 1e17, 1e21, 1e22, 1e23, 123456789.0,
                                      DBL_MAX, -DBL_MAX, DBL_MIN, DBL_EPSILON, 4.9406564584124654e-324,
                                      2.2250738585072009e-308, 0.1, 0.2, 0.3, 1.0 / 3, 2.0 / 3, 3.14159265358979,
                                      5e-324, 1.7976931348623157e308, 0.05, 0.25, 0.45, 0.55, 1e308, 1e-308};
        return edge[below(sizeof edge / sizeof *edge)];
    }
    case 10: return below(2) ? INFINITY : below(2) ? -INFINITY : below(2) ? NAN : -NAN;
    default: return from_bits((v & 0x800fffffffffffffull) | ((uint64_t)(1023 - 40 + below(80)) << 52));
    }
}

static int random_fp_prec(void)
{
    switch (below(10)) {
    case 0: case 1: return -1;
    case 2: return -2;
    case 3: case 4: return (int)below(4);
    case 5: case 6: return (int)below(18);
    case 7: return (int)below(40);
    case 8: return (int)below(120);
    default: { static const int big[] = {200, 330, 400, 767, 800, 1074, 1100}; return big[below(7)]; }
    }
}

static void test_doubles(void **state)
{
    static const char convs[] = "feEgGF";
    char fmt[64];
    unsigned i, c;
    int k, quirk;
    (void)state;
    for (i = 0; i < 200000; i++) {
        c = below(6);
        make_spec(fmt, "-+ #0", random_width(), random_fp_prec(), below(20) ? "" : "l", convs[c]);
        check(fmt, random_double());
    }
    /* default and small precisions on every power of ten and its neighbours */
    for (k = -324; k <= 308; k++) {
        char s[16];
        double d;
        sprintf(s, "1e%d", k);
        d = strtod(s, NULL);
        check("%g %e %f %.0f %.1g %.3g %.17g %.0e %#g %G %E", d, d, d, d, d, d, d, d, d, d, d);
        check("%g %e %f %.17g", nextafter(d, 0.0), nextafter(d, 0.0), nextafter(d, 0.0), nextafter(d, 0.0));
        check("%g %e %f %.17g", nextafter(d, INFINITY), nextafter(d, INFINITY), nextafter(d, INFINITY),
              nextafter(d, INFINITY));
    }
    /* every power of two, whole */
    for (k = -1074; k <= 1023; k++) {
        double d = ldexp(1.0, k);
        check("%.1100f|%.800e|%.800g|%g", d, d, d, d);
    }
    /* ties at every precision: n / 2^j has j digits after the point, the last a 5 */
    for (i = 0; i < 20000; i++) {
        int j = 1 + (int)below(25);
        double d = ldexp((double)(next64() >> below(64) | 1), -j);
        char f2[16];
        sprintf(f2, "%%.%df", (int)below((unsigned)j + 1));
        check(f2, d);
        check(f2, -d);
        sprintf(f2, "%%.%de", (int)below(20));
        check(f2, d);
        sprintf(f2, "%%.%dg", (int)below(20));
        check(f2, d);
    }
    for (k = 0; k < 200; k++) {
        double d = k + 0.5;
        check("%.0f %.0e %.1g %.2g %.0f", d, d, d, d, -d);
        check("%.1f %.2f %.3f", k / 8.0, k / 16.0, k / 32.0);
    }
    /* '*' precision and width. (When a loaded library has registered printf
     * hooks, glibc takes its positional path, where "%0*g" with a negative
     * width pads with zeros on the right: libquadmath does, under ASan.
     * dmc_vformat pads with spaces, as glibc's ordinary path does.) */
    {
        char b[16];
        snprintf(b, sizeof b, "%0*g|", -5, 1.0);
        quirk = strcmp(b, "1    |") != 0;
        if (quirk)
            print_message("vsnprintf pads \"%%0*g\" (width -5) of 1 as \"%s\": negative widths of %%0*g left out\n", b);
    }
    for (i = 0; i < 5000; i++) {
        double d = random_double();
        int w = (int)below(50) - 20, p = (int)below(40) - 5;
        if (quirk && w < 0)
            w = -w;
        check("%*.*f|%-*.*e|%0*.*g|%.*G", w, p, d, w, p, d, w, p, d, p, d);
    }
    /* a long double is consumed, not converted */
    {
        char b[64];
        assert_int_equal(dmc_format(b, sizeof b, "%Lf|%-8.3Lg|%+LE|%d", 1.5L, 2.5L, 3.5L, 7), 18);
        assert_string_equal(b, "%Lf|%-8.3Lg|%+LE|7");
        assert_int_equal(dmc_format(b, sizeof b, "%a|%5.2A|%La|%s", 1.0, 2.0, 3.0L, "next"), 16);
        assert_string_equal(b, "%a|%5.2A|%a|next");
    }
    check("[%f] [%e] [%g] [%F] [%E] [%G]", NAN, -NAN, INFINITY, -INFINITY, NAN, -NAN);
    check("[%010f] [%-10f] [%+f] [% f] [%010e] [%+G] [% -8g] [%08.3F]", INFINITY, -NAN, NAN, NAN, -INFINITY,
          INFINITY, -INFINITY, NAN);
    check("[%#.0f] [%#.0e] [%#g] [%#.3g] [%#G] [%#.0g] [%#g]", 1.0, 1.0, 1.0, 100.0, 0.0, 5.0, 123456789.0);
    check("[%.0f] [%.0f] [%.0f] [%.1f] [%.0f] [%.2e] [%g] [%g]", 0.5, 1.5, 2.5, 0.25, -0.4, 1.125, 1e-5, 0.0001);
    check("[%f] [%g] [%e] [%.0f] [%.40f]", DBL_MAX, DBL_MAX, 4.9406564584124654e-324, DBL_MAX, DBL_MIN);
    check("[%g] [%g] [%g] [%g] [%g] [%g]", -0.0, 100000.0, 999999.0, 999999.5, 1000000.0, 0.00009999995);
    expect_no_failures();
}

/* ---- truncation ------------------------------------------------------------------------ */

static void test_truncation(void **state)
{
    static const char *const fmts[] = {"%d", "%s", "%u items %s", "%.3f|%g|%e", "%-10s|%5d|%x", "%c%c%c",
                                       "no conversion at all", "%.4s at byte %llu", "%p %p"};
    char want[256], got[256];
    unsigned f;
    size_t size;
    (void)state;
    for (f = 0; f < sizeof fmts / sizeof *fmts; f++) {
        for (size = 0; size < 60; size++) {
            int nw = 0, ng = 0;
            memset(want, 'x', sizeof want);
            memset(got, 'x', sizeof got);
            switch (f) {
            case 0: nw = snprintf(want, size, fmts[f], -123456789); ng = dmc_format(got, size, "%d", -123456789); break;
            case 1: nw = snprintf(want, size, fmts[f], "a string of some length"); ng = dmc_format(got, size, "%s", "a string of some length"); break;
            case 2: nw = snprintf(want, size, fmts[f], 42u, "left"); ng = dmc_format(got, size, "%u items %s", 42u, "left"); break;
            case 3: nw = snprintf(want, size, fmts[f], 3.14159, 2.5e-7, -1e300); ng = dmc_format(got, size, "%.3f|%g|%e", 3.14159, 2.5e-7, -1e300); break;
            case 4: nw = snprintf(want, size, fmts[f], "ab", 7, 255u); ng = dmc_format(got, size, "%-10s|%5d|%x", "ab", 7, 255u); break;
            case 5: nw = snprintf(want, size, fmts[f], 'a', 0, 'c'); ng = dmc_format(got, size, "%c%c%c", 'a', 0, 'c'); break;
            case 6: nw = snprintf(want, size, "%s", fmts[f]); ng = dmc_format(got, size, "no conversion at all"); break;
            case 7: nw = snprintf(want, size, fmts[f], "SEGMENT", 12345ull); ng = dmc_format(got, size, "%.4s at byte %llu", "SEGMENT", 12345ull); break;
            default: nw = snprintf(want, size, fmts[f], (void *)want, NULL); ng = dmc_format(got, size, "%p %p", (void *)want, NULL); break;
            }
            assert_int_equal(nw, ng);
            assert_memory_equal(want, got, sizeof want);
        }
    }
    /* size 0 writes nothing, and out may be NULL */
    assert_int_equal(dmc_format(NULL, 0, "%s %d %g", "abc", 12, 0.5), 10);
    /* dmc_copy_string: snprintf(out, size, "%s", src) */
    for (size = 0; size < 40; size++) {
        const char *src = "copied into a buffer of every size";
        memset(want, 'x', sizeof want);
        memset(got, 'x', sizeof got);
        assert_int_equal(snprintf(want, size, "%s", src), (int)dmc_copy_string(got, size, src));
        assert_memory_equal(want, got, sizeof want);
    }
    {
        char b[16] = "abcdef";
        assert_int_equal(dmc_copy_string(b, sizeof b, b), 6);
        assert_string_equal(b, "abcdef");
        assert_int_equal(dmc_copy_string(b, 3, b + 2), 4);
        assert_string_equal(b, "cd");
    }
}

/* ---- dmc_fail and the formats the library's messages use ----------------------------------- */

static void test_dmc_fail(void **state)
{
    dmc_error err;
    char want[2100], big[2000];
    const char chunk[4] = {'C', 'O', 'N', 'N'};
    (void)state;
    memset(big, 'm', sizeof big - 1);
    big[sizeof big - 1] = '\0';
    assert_int_equal(dmc_fail(&err, DMC_ERROR_FORMAT, "long: %s %d", big, 5), DMC_ERROR_FORMAT);
    assert_int_equal(err.status, DMC_ERROR_FORMAT);
    snprintf(want, sizeof want, "long: %s %d", big, 5);
    want[sizeof err.message - 1] = '\0';
    assert_string_equal(err.message, want);
    assert_int_equal(strlen(err.message), sizeof err.message - 1);
    assert_int_equal(dmc_fail(NULL, DMC_ERROR_IO, "%s", "nowhere"), DMC_ERROR_IO);
    /* the shapes of the library's messages: every conversion its dmc_fail calls use */
    dmc_fail(&err, DMC_ERROR_FORMAT, "CRC mismatch in chunk %.4s at byte %llu", chunk, 123456789012ull);
    assert_string_equal(err.message, "CRC mismatch in chunk CONN at byte 123456789012");
    check("CRC mismatch in chunk %.4s at byte %llu", chunk, 123456789012ull);
    check("SEGM %u: its positions would leave float's range (|%c| up to %g; steps %g, %g, %g)", 3u, 'y', 3.4e38,
          1e-7, 0.5, 12345.678);
    check("clip %u: %.0f frames at %g fps exceed the limit", 2u, 1e9 + 0.5, 29.97);
    check("vmap: extra output vertex %u maps to vertex %lld of %u", 7u, -3ll, 100u);
    check("the file needs more than the memory limit of %llu bytes (%s)", 18446744073709551615ull, "memory");
    check("CONN: %u triangles need at least %llu bytes, the chunk has %zu", 4000000000u, 48000000000ull, (size_t)12);
    check("SEGM %u: unknown flags 0x%x", 9u, 0xfeu);
    check("format version %u.%u is not supported (this decoder reads %d.x)", 2u, 0u, 1);
    check("%s:%zu: vertex %c coordinate \"%.*s\" is not a number", "a.obj", (size_t)17, 'x', 5, "1.5e+zz");
    check("SEGM %u: the mean leaves float's range (mean_step %g)", 1u, 6.02214076e23);
    check("%s: %.200s", "file.gltf", big);
    expect_no_failures();
}

int main(void)
{
    /* DMC_FORMAT_SEED=N: another sequence of random cases (the default is fixed) */
    const char *seed = getenv("DMC_FORMAT_SEED");
    if (seed && *seed)
        rng ^= strtoull(seed, NULL, 10) * 0x9e3779b97f4a7c15ull;
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_integers),
        cmocka_unit_test(test_chars_strings_pointers),
        cmocka_unit_test(test_doubles),
        cmocka_unit_test(test_truncation),
        cmocka_unit_test(test_dmc_fail),
    };
    return cmocka_run_group_tests_name("format", tests, NULL, NULL);
}
