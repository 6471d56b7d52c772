/*
 * format.c - dmc_vformat, the library's own small vsnprintf.
 *
 * dmc_fail formats every error message with it, natively and in the
 * WebAssembly decoder, so both give the same bytes and the wasm does not
 * link libc's printf (musl's vfprintf and its float code, about 4.5 KB).
 * Its output is glibc's (tests/unit/test_format.c compares the two over
 * every conversion, flag, width and precision below):
 *
 *   flags - + space # 0, width and precision (digits or *), lengths
 *   hh h l ll j z t (and L, q as ll), conversions d i u o x X c s p % f F
 *   e E g G; %s of NULL is "(null)" (or "" when the precision is below 6),
 *   %p of NULL "(nil)"; anything else ("%y") is written back as glibc
 *   writes an unknown conversion (its flags, width and precision
 *   normalised) and consumes no argument. A % that the end of the format
 *   cuts short is written back too (glibc fails with -1).
 *
 * Floating point is exact: the double m * 2^e becomes the decimal integer
 * m * 2^e or m * 5^-e (base 1e9 limbs, at most 767 digits), every digit of
 * its value, and is then rounded in decimal to nearest, ties to even, as
 * glibc does in the default rounding mode. No libm.
 *
 * Not supported, and the library uses none: a long double (%Lf, %Le, %Lg)
 * is consumed and the conversion written back ("%Lf", "%-8.3Lg"), since
 * converting the wasm's 128-bit long double would link soft-float code
 * (0.65 KB); so is %a's double ("%a"); %n consumes its pointer and stores
 * nothing; %lc and %ls write characters below 128 as themselves, others as
 * '?' (glibc fails on those in the C locale).
 */
#include "internal.h"

#include <limits.h>
#include <stddef.h>

enum { F_LEFT = 1, F_PLUS = 2, F_SPACE = 4, F_ALT = 8, F_ZERO = 16 };
enum { L_NONE, L_HH, L_H, L_L, L_LL, L_J, L_Z, L_T, L_LD };

/* The output: the first size - 1 bytes go to out, len counts them all. */
typedef struct {
    char *out;
    size_t size, len;
} sink;

static void put(sink *s, char c)
{
    if (s->len + 1 < s->size)
        s->out[s->len] = c;
    s->len++;
}

static void put_n(sink *s, char c, size_t n)
{
    while (n--)
        put(s, c);
}

static void put_s(sink *s, const char *p, size_t n)
{
    while (n--)
        put(s, *p++);
}

static void put_uint(sink *s, unsigned v)
{
    if (v >= 10)
        put_uint(s, v / 10);
    put(s, (char)('0' + v % 10));
}

/* The padding of a field n bytes long that starts with the prefix pre (a
 * sign, "0x"): spaces before it, zeros after the prefix, or spaces after
 * it (F_LEFT). Returns the fill for field_end. */
static size_t field_begin(sink *s, int flags, size_t width, const char *pre, size_t n)
{
    size_t fill = width > n ? width - n : 0;
    if (!(flags & (F_LEFT | F_ZERO)))
        put_n(s, ' ', fill);
    put_s(s, pre, strlen(pre));
    if (flags & F_ZERO)
        put_n(s, '0', fill);
    return fill;
}

static void field_end(sink *s, int flags, size_t fill)
{
    if (flags & F_LEFT)
        put_n(s, ' ', fill);
}

static void fmt_int(sink *s, int flags, size_t width, int prec, uintmax_t v, int neg, unsigned base, int conv)
{
    char buf[sizeof(uintmax_t) * 3 + 1], pre[4] = {0, 0, 0, 0}, *q = pre;
    const char *digits = conv == 'X' ? "0123456789ABCDEF" : "0123456789abcdef";
    char *p = buf + sizeof buf;
    size_t nd, nz, fill;
    /* the sign: d and i, and (as in glibc) p */
    if (conv == 'd' || conv == 'i' || conv == 'p')
        *q = neg ? '-' : flags & F_PLUS ? '+' : flags & F_SPACE ? ' ' : 0;
    if (*q)
        q++;
    if (base == 16 && (flags & F_ALT) && v) {
        *q++ = '0';
        *q = conv == 'X' ? 'X' : 'x';
    }
    for (; v; v /= base)
        *--p = digits[v % base];
    nd = (size_t)(buf + sizeof buf - p);
    if (prec < 0)
        prec = 1;
    else
        flags &= ~F_ZERO;
    nz = (size_t)prec > nd ? (size_t)prec - nd : 0;
    if (base == 8 && (flags & F_ALT) && nz == 0)
        nz = 1; /* the first digit of %#o is a 0 */
    fill = field_begin(s, flags, width, pre, strlen(pre) + nz + nd);
    put_n(s, '0', nz);
    put_s(s, p, nd);
    field_end(s, flags, fill);
}

static void fmt_str(sink *s, int flags, size_t width, const char *str, size_t n)
{
    size_t fill = field_begin(s, flags & ~F_ZERO, width, "", n);
    put_s(s, str, n);
    field_end(s, flags, fill);
}

/* ---- floating point ----------------------------------------------------------------------- */

/* 2^1024 has 309 digits, 2^53 * 5^1074 has 767: 86 limbs of 9 digits */
#define FMT_LIMBS 90

/* A decimal: d[0].d[1]...d[n-1] * 10^x, no trailing zeros; zero is n = 0. */
typedef struct {
    char d[FMT_LIMBS * 9];
    int n, x;
} decimal;

static void mul_limbs(uint32_t *limb, int *n, uint32_t f)
{
    uint64_t c = 0;
    int i;
    for (i = 0; i < *n; i++) {
        c += (uint64_t)limb[i] * f;
        limb[i] = (uint32_t)(c % 1000000000u);
        c /= 1000000000u; /* below f, one limb */
    }
    if (c)
        limb[(*n)++] = (uint32_t)c;
}

/* Every decimal digit of the finite double with these bits (sign ignored). */
static void to_decimal(uint64_t bits, decimal *r)
{
    uint32_t limb[FMT_LIMBS], t;
    uint64_t m = bits & (((uint64_t)1 << 52) - 1);
    int e = (int)(bits >> 52 & 0x7ff), n = 0, p, k, i, nd = 0;
    if (e)
        m |= (uint64_t)1 << 52, e -= 1075;
    else
        e = -1074;
    r->n = r->x = 0;
    if (!m)
        return;
    for (; m; m /= 1000000000u)
        limb[n++] = (uint32_t)(m % 1000000000u);
    p = e < 0 ? e : 0; /* m * 2^e = m * 5^-e * 10^e */
    for (; e > 0; e -= k) {
        k = e < 29 ? e : 29;
        mul_limbs(limb, &n, (uint32_t)1 << k);
    }
    for (; e < 0; e += k) {
        uint32_t f = 1;
        k = -e < 12 ? -e : 12;
        for (i = 0; i < k; i++)
            f *= 5;
        mul_limbs(limb, &n, f);
    }
    for (t = limb[n - 1]; t; t /= 10)
        nd++;
    for (i = nd, t = limb[n - 1]; i > 0; t /= 10)
        r->d[--i] = (char)('0' + t % 10);
    for (k = n - 2; k >= 0; k--, nd += 9)
        for (i = 8, t = limb[k]; i >= 0; i--, t /= 10)
            r->d[nd + i] = (char)('0' + t % 10);
    r->x = nd - 1 + p;
    while (r->d[nd - 1] == '0')
        nd--;
    r->n = nd;
}

/* Keeps the first `keep` digits, rounding to nearest, ties to even. */
static void round_at(decimal *r, long keep)
{
    int i, up;
    if (keep >= r->n)
        return;
    if (keep < 0) {
        r->n = 0;
        return;
    }
    i = (int)keep;
    up = r->d[i] > '5' || (r->d[i] == '5' && (r->n > i + 1 || (i > 0 && (r->d[i - 1] & 1))));
    r->n = i;
    if (up) {
        while (--i >= 0 && r->d[i] == '9')
            ;
        if (i < 0) {
            r->d[0] = '1';
            r->n = 1;
            r->x++;
        } else {
            r->d[i]++;
            r->n = i + 1;
        }
    }
    while (r->n > 0 && r->d[r->n - 1] == '0')
        r->n--;
}

static char digit_at(const decimal *r, long i)
{
    return i >= 0 && i < r->n ? r->d[i] : '0';
}

/* The digits of the rounded r in style 'f' or 'e', prec after the point. */
static void fp_body(sink *s, const decimal *r, int style, long prec, int flags, int upper)
{
    long i, x = style == 'f' ? r->x : 0; /* the last digit before the point */
    if (x < 0)
        put(s, '0');
    for (i = 0; i <= x; i++)
        put(s, digit_at(r, i));
    if (prec || (flags & F_ALT))
        put(s, '.');
    for (i = 1; i <= prec; i++)
        put(s, digit_at(r, x + i));
    if (style == 'e') {
        unsigned e = (unsigned)(r->x < 0 ? -r->x : r->x);
        put(s, upper ? 'E' : 'e');
        put(s, r->x < 0 ? '-' : '+');
        if (e < 10)
            put(s, '0');
        put_uint(s, e);
    }
}

static void fmt_float(sink *s, int flags, size_t width, long prec, double v, int conv)
{
    decimal r;
    uint64_t bits;
    sink count = {NULL, 0, 0};
    char pre[2] = {0, 0};
    size_t fill;
    int upper = conv < 'a', style = conv | 32;
    memcpy(&bits, &v, sizeof bits);
    pre[0] = bits >> 63 ? '-' : flags & F_PLUS ? '+' : flags & F_SPACE ? ' ' : 0;
    if ((bits >> 52 & 0x7ff) == 0x7ff) {
        const char *t = bits << 12 ? (upper ? "NAN" : "nan") : (upper ? "INF" : "inf");
        flags &= ~F_ZERO;
        fill = field_begin(s, flags, width, pre, strlen(pre) + 3);
        put_s(s, t, 3);
        field_end(s, flags, fill);
        return;
    }
    to_decimal(bits, &r);
    if (prec < 0)
        prec = 6;
    if (style == 'g') {
        long P = prec ? prec : 1;
        int x0 = r.x;
        round_at(&r, P);
        if (P > r.x && r.x >= -4)
            style = 'f', prec = P - 1 - r.x;
        else
            style = 'e', prec = x0 == P - 1 && r.x == P ? 0 : P - 1;
        /* (999999.7 is 1e+06 by its rounded exponent, 999999 by the
         * unrounded one: glibc then keeps the 0 decimals of the latter, and
         * %#g writes "1.e+06", not C99's "1.00000e+06". The same here.) */
        if (!(flags & F_ALT)) { /* no trailing zeros */
            long last = r.n - 1 - (style == 'f' ? r.x : 0);
            if (prec > last)
                prec = last > 0 ? last : 0;
        }
    } else {
        round_at(&r, style == 'f' ? r.x + prec + 1 : prec + 1);
    }
    fp_body(&count, &r, style, prec, flags, upper);
    fill = field_begin(s, flags, width, pre, strlen(pre) + count.len);
    fp_body(s, &r, style, prec, flags, upper);
    field_end(s, flags, fill);
}

/* ---- the format ------------------------------------------------------------------------- */

/* An unknown conversion, written back as glibc writes it (0 and - not
 * together: the 0 is dropped). A % at the end of the format, which glibc
 * rejects (returning -1), is written as it stands. */
static void fmt_unknown(sink *s, int flags, size_t width, int prec, char conv)
{
    put(s, '%');
    if (flags & F_ALT)
        put(s, '#');
    if (flags & F_PLUS)
        put(s, '+');
    else if (flags & F_SPACE)
        put(s, ' ');
    if (flags & F_LEFT)
        put(s, '-');
    if (flags & F_ZERO)
        put(s, '0');
    if (width)
        put_uint(s, (unsigned)width);
    if (prec >= 0) {
        put(s, '.');
        put_uint(s, (unsigned)prec);
    }
    if (conv)
        put(s, conv);
}

static int read_number(const char **f)
{
    int v = 0;
    for (; **f >= '0' && **f <= '9'; (*f)++)
        v = v > (INT_MAX - 9) / 10 ? INT_MAX : v * 10 + (**f - '0');
    return v;
}

int dmc_vformat(char *out, size_t size, const char *fmt, va_list ap)
{
    sink s;
    const char *f = fmt;
    s.out = out;
    s.size = size;
    s.len = 0;
    while (*f) {
        int flags = 0, prec = -1, len = L_NONE, neg = 0;
        size_t width = 0;
        unsigned base = 10;
        uintmax_t v = 0;
        char conv;
        if (*f != '%') {
            put(&s, *f++);
            continue;
        }
        for (f++;; f++) {
            int fl = *f == '-' ? F_LEFT : *f == '+' ? F_PLUS : *f == ' ' ? F_SPACE : *f == '#' ? F_ALT : *f == '0' ? F_ZERO : 0;
            if (!fl)
                break;
            flags |= fl;
        }
        if (*f == '*') {
            int w = va_arg(ap, int);
            f++;
            if (w < 0)
                flags |= F_LEFT;
            width = w < 0 ? 0u - (unsigned)w : (unsigned)w;
        } else {
            width = (size_t)read_number(&f);
        }
        if (*f == '.') {
            f++;
            if (*f == '*') {
                prec = va_arg(ap, int);
                f++;
                if (prec < 0)
                    prec = -1;
            } else {
                prec = read_number(&f);
            }
        }
        switch (*f) {
        case 'h': len = f[1] == 'h' ? (f++, L_HH) : L_H; f++; break;
        case 'l': len = f[1] == 'l' ? (f++, L_LL) : L_L; f++; break;
        case 'q': len = L_LL; f++; break;
        case 'L': len = L_LD; f++; break;
        case 'j': len = L_J; f++; break;
        case 'z': case 'Z': len = L_Z; f++; break;
        case 't': len = L_T; f++; break;
        }
        conv = *f;
        if (conv)
            f++;
        if (flags & F_LEFT)
            flags &= ~F_ZERO;
        switch (conv) {
        case 'd': case 'i': {
            intmax_t x;
            switch (len) {
            case L_HH: x = (signed char)va_arg(ap, int); break;
            case L_H: x = (short)va_arg(ap, int); break;
            case L_L: x = va_arg(ap, long); break;
            case L_LL: case L_LD: x = va_arg(ap, long long); break;
            case L_J: x = va_arg(ap, intmax_t); break;
            case L_Z: {
                size_t z = va_arg(ap, size_t); /* the signed size_t */
                x = z > SIZE_MAX / 2 ? -(intmax_t)(SIZE_MAX - z) - 1 : (intmax_t)z;
                break;
            }
            case L_T: x = va_arg(ap, ptrdiff_t); break;
            default: x = va_arg(ap, int); break;
            }
            neg = x < 0;
            v = neg ? 0u - (uintmax_t)x : (uintmax_t)x;
            fmt_int(&s, flags, width, prec, v, neg, 10, conv);
            break;
        }
        case 'o': case 'u': case 'x': case 'X':
            switch (len) {
            case L_HH: v = (unsigned char)va_arg(ap, unsigned); break;
            case L_H: v = (unsigned short)va_arg(ap, unsigned); break;
            case L_L: v = va_arg(ap, unsigned long); break;
            case L_LL: case L_LD: v = va_arg(ap, unsigned long long); break;
            case L_J: v = va_arg(ap, uintmax_t); break;
            case L_Z: v = va_arg(ap, size_t); break;
            case L_T: v = (size_t)va_arg(ap, ptrdiff_t); break;
            default: v = va_arg(ap, unsigned); break;
            }
            base = conv == 'o' ? 8 : conv == 'u' ? 10 : 16;
            fmt_int(&s, flags, width, prec, v, 0, base, conv);
            break;
        case 'p': {
            const void *ptr = va_arg(ap, const void *);
            if (ptr)
                fmt_int(&s, flags | F_ALT, width, prec, (uintptr_t)ptr, 0, 16, 'p');
            else
                fmt_str(&s, flags, width, "(nil)", 5);
            break;
        }
        case 'c': {
            int c = va_arg(ap, int);
            char ch = (char)(len == L_L && (c < 0 || c >= 128) ? '?' : c);
            fmt_str(&s, flags, width, &ch, 1);
            break;
        }
        case 's': {
            size_t n = 0, fill;
            if (len == L_L) {
                const wchar_t *w = va_arg(ap, const wchar_t *);
                if (!w)
                    w = L"(null)";
                while (w[n] && (prec < 0 || n < (size_t)prec))
                    n++;
                fill = field_begin(&s, flags & ~F_ZERO, width, "", n);
                for (; *w && n; w++, n--)
                    put(&s, (char)((unsigned long)*w < 128 ? *w : '?'));
                field_end(&s, flags, fill);
            } else {
                const char *str = va_arg(ap, const char *);
                if (!str)
                    str = prec < 0 || prec >= 6 ? "(null)" : "";
                while ((prec < 0 || n < (size_t)prec) && str[n])
                    n++;
                fmt_str(&s, flags, width, str, n);
            }
            break;
        }
        case 'f': case 'F': case 'e': case 'E': case 'g': case 'G':
            if (len == L_LD) { /* consumed, not converted: see the top */
                (void)va_arg(ap, long double);
                fmt_unknown(&s, flags, width, prec, 'L');
                put(&s, conv);
            } else {
                fmt_float(&s, flags, width, prec, va_arg(ap, double), conv);
            }
            break;
        case 'a': case 'A': /* not supported, but its argument consumed */
            if (len == L_LD)
                (void)va_arg(ap, long double);
            else
                (void)va_arg(ap, double);
            fmt_unknown(&s, flags, width, prec, conv);
            break;
        case 'n': /* consumed, nothing stored */
            (void)va_arg(ap, void *);
            break;
        case '%':
            put(&s, '%');
            break;
        default:
            fmt_unknown(&s, flags, width, prec, conv);
            break;
        }
    }
    if (size)
        out[s.len < size ? s.len : size - 1] = '\0';
    return s.len > INT_MAX ? -1 : (int)s.len;
}

int dmc_format(char *out, size_t size, const char *fmt, ...)
{
    va_list ap;
    int n;
    va_start(ap, fmt);
    n = dmc_vformat(out, size, fmt, ap);
    va_end(ap);
    return n;
}

size_t dmc_copy_string(char *out, size_t size, const char *src)
{
    size_t n = strlen(src);
    if (size) {
        size_t k = n < size ? n : size - 1;
        memmove(out, src, k);
        out[k] = '\0';
    }
    return n;
}
