/*
 * The line protocol, firmware side.  Grammar (the host side and the full text are in
 * mfmlab/rig/protocol.py):
 *
 *   request = CMD " " SEQ *(" " ARG) "*" HH [CR] LF      (at most 64 bytes before CR/LF)
 *   reply   = ("OK" / "ERR") " " (SEQ / "-") *(" " FIELD) "*" HH LF
 *
 * bytes 0x20-0x7E only; SEQ decimal 0-65535; HH = CRC-8 (poly 0x07, init 0x00, no reflection)
 * of every byte before the '*', two hex digits.  A request that cannot be trusted (too long,
 * bad byte, bad checksum) is answered with SEQ "-"; an empty line is ignored (the host's resync).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "rig.h"

enum { E_CHECKSUM = 1, E_TOOLONG = 2, E_CHARSET = 3, E_SYNTAX = 4, E_UNKNOWN = 5, E_RANGE = 6 };

static char line[LINE_MAX + 2];
static uint8_t len;
static uint8_t overflow;
static char out[112];

uint8_t crc8(const char *s, uint8_t n)
{
    uint8_t crc = 0;
    while (n--) {
        crc ^= (uint8_t)*s++;
        for (uint8_t i = 0; i < 8; i++)
            crc = (crc & 0x80) ? (uint8_t)((crc << 1) ^ 0x07) : (uint8_t)(crc << 1);
    }
    return crc;
}

static void send(const char *payload)
{
    static const char hex[] = "0123456789ABCDEF";
    uint8_t n = (uint8_t)strlen(payload);
    uint8_t c = crc8(payload, n);
    char tail[5] = {'*', hex[c >> 4], hex[c & 15], '\n', 0};
    uart_puts(payload);
    uart_puts(tail);
}

static void error(const char *seq, uint8_t code, const char *text)
{
    snprintf(out, sizeof out, "ERR %s %u %s", seq, code, text);
    send(out);
}

static int8_t hexval(char c)
{
    if (c >= '0' && c <= '9') return (int8_t)(c - '0');
    if (c >= 'A' && c <= 'F') return (int8_t)(c - 'A' + 10);
    if (c >= 'a' && c <= 'f') return (int8_t)(c - 'a' + 10);
    return -1;
}

/* strict decimal integer: optional '-', 1-6 digits, nothing else */
static uint8_t parse_int(const char *s, int32_t *v)
{
    uint8_t neg = 0, nd = 0;
    int32_t x = 0;
    if (*s == '-') { neg = 1; s++; }
    while (*s) {
        if (*s < '0' || *s > '9' || ++nd > 6) return 0;
        x = x * 10 + (*s++ - '0');
    }
    if (!nd) return 0;
    *v = neg ? -x : x;
    return 1;
}

static const char *state_name(uint8_t st)
{
    switch (st) {
    case ST_HOLD: return "HOLD";
    case ST_RUN1: return "RUN1";
    case ST_RUN2: return "RUN2";
    case ST_DONE1: return "DONE1";
    default: return "IDLE";
    }
}

static void dispatch(char *payload)
{
    char *tok[4];
    uint8_t nt = 0;
    char *p = payload;
    /* split on single spaces; an empty token (double space, leading/trailing space) is a syntax error */
    tok[nt++] = p;
    for (; *p; p++) {
        if (*p == ' ') {
            *p = 0;
            if (nt == 4) { error("-", E_SYNTAX, "too many fields"); return; }
            tok[nt++] = p + 1;
        }
    }
    for (uint8_t i = 0; i < nt; i++)
        if (!*tok[i]) { error("-", E_SYNTAX, "empty field"); return; }
    if (nt < 2) { error("-", E_SYNTAX, "missing sequence number"); return; }
    int32_t seqv;
    const char *seq = tok[1];
    if (tok[1][0] == '-' || !parse_int(tok[1], &seqv) || seqv > 65535) {
        error("-", E_SYNTAX, "bad sequence number");
        return;
    }
    const char *cmd = tok[0];
    uint8_t nargs = (uint8_t)(nt - 2);
    int32_t arg = 0;

    if (!strcmp(cmd, "PING") || !strcmp(cmd, "INFO") || !strcmp(cmd, "RPM") ||
        !strcmp(cmd, "STATUS") || !strcmp(cmd, "STOP") || !strcmp(cmd, "HANG")) {
        if (nargs != 0) { error(seq, E_SYNTAX, "takes no argument"); return; }
    } else if (!strcmp(cmd, "RUN") || !strcmp(cmd, "SERVO")) {
        if (nargs != 1 || !parse_int(tok[2], &arg)) { error(seq, E_SYNTAX, "needs one integer argument"); return; }
    } else {
        error(seq, E_UNKNOWN, "unknown command");
        return;
    }

    if (!strcmp(cmd, "PING")) {
        snprintf(out, sizeof out, "OK %s PONG", seq);
    } else if (!strcmp(cmd, "INFO")) {
        snprintf(out, sizeof out, "OK %s FW=%s-%s BUILD=%s MCU=atmega328p F_CPU=16000000", seq,
                 FW_NAME, FW_VERSION, BUILD_HASH);
    } else if (!strcmp(cmd, "RPM")) {
        uint32_t r = hall_rpm_x10();
        snprintf(out, sizeof out, "OK %s RPM=%lu.%lu REVS=%lu", seq, (unsigned long)(r / 10),
                 (unsigned long)(r % 10), (unsigned long)hall_revs());
    } else if (!strcmp(cmd, "STATUS")) {
        snprintf(out, sizeof out, "OK %s ST=%s A=%d P=%u T=%lu W=%u R=%s", seq, state_name(rig_state()),
                 servo_mrad(), servo_pulse_us(), (unsigned long)clock_ms(), rig_watchdog_tripped(),
                 rig_reset_cause());
    } else if (!strcmp(cmd, "STOP")) {
        rig_stop();
        snprintf(out, sizeof out, "OK %s STOP", seq);
    } else if (!strcmp(cmd, "RUN")) {
        if (arg != 1 && arg != 2) { error(seq, E_RANGE, "program must be 1 or 2"); return; }
        rig_run((uint8_t)arg);
        snprintf(out, sizeof out, "OK %s RUN %ld T=%lu", seq, (long)arg, (unsigned long)clock_ms());
    } else if (!strcmp(cmd, "SERVO")) {
        if (arg < -SERVO_LIMIT_MRAD || arg > SERVO_LIMIT_MRAD) {
            error(seq, E_RANGE, "angle must be -2700..2700 mrad");
            return;
        }
        rig_servo((int16_t)arg);
        snprintf(out, sizeof out, "OK %s SERVO %ld P=%u", seq, (long)arg, pulse_us_for((int16_t)arg));
    } else { /* HANG: test hook for the hardware watchdog: reply, then stop petting it */
        snprintf(out, sizeof out, "OK %s HANG", seq);
        send(out);
        rig_hang();
    }
    rig_touch();                                        /* only a request answered OK feeds the host watchdog */
    send(out);
}

static void end_of_line(void)
{
    if (overflow) { error("-", E_TOOLONG, "line too long"); return; }
    if (len && line[len - 1] == '\r') len--;
    if (!len) return;                                   /* empty line: resync, no reply */
    for (uint8_t i = 0; i < len; i++)
        if ((uint8_t)line[i] < 0x20 || (uint8_t)line[i] > 0x7E) { error("-", E_CHARSET, "non-ascii byte"); return; }
    if (len < 4 || line[len - 3] != '*') { error("-", E_CHECKSUM, "missing checksum"); return; }
    int8_t h = hexval(line[len - 2]), l = hexval(line[len - 1]);
    if (h < 0 || l < 0) { error("-", E_CHECKSUM, "missing checksum"); return; }
    uint8_t n = (uint8_t)(len - 3);
    if (crc8(line, n) != (uint8_t)((h << 4) | l)) { error("-", E_CHECKSUM, "bad checksum"); return; }
    line[n] = 0;
    dispatch(line);
}

void proto_byte(uint8_t c)
{
    if (c == '\n') {
        end_of_line();
        len = 0;
        overflow = 0;
        return;
    }
    if (len < LINE_MAX + 1) line[len++] = (char)c;      /* one spare byte for a trailing CR */
    else overflow = 1;
    if (len == LINE_MAX + 1 && line[LINE_MAX] != '\r') overflow = 1;
}
