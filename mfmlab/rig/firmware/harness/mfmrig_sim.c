/*
 * mfmrig-sim: run the unmodified mfmrig firmware (.elf) in libsimavr with
 *   - its UART0 bridged to a pseudo-terminal (printed on stdout as "PTY /dev/pts/N"),
 *   - Hall-effect pulses on PD2 (INT0) at a chosen rotor speed (one active-low pulse per rev),
 *   - a log of every servo pulse on PB1 (OC1A) and of every request line end, in simulated cycles.
 *
 * Usage: mfmrig-sim [--rpm R] [--speed S] [--log FILE] FIRMWARE.elf
 *   --speed S   simulated seconds per wall-clock second (default 1 = real time; 0 = as fast as
 *               the host allows).  The throttle keeps simulated time within ~1 ms of
 *               S * wall time; a 1 ms heartbeat timer bounds how far an idle (sleeping) MCU
 *               can jump ahead, so host-side timeouts mean what they say.
 *   --log FILE  line-buffered text log:
 *                 F <hz>                  the simulated clock frequency
 *                 P <rise> <fall>         one servo pulse (cycles of its rising and falling edge)
 *                 N <cycle>               a '\n' delivered to the UART (the end of a request)
 *                 H <cycle> <rpm>         the Hall rotor speed changed
 *                 W <cycle>               the MCU was reset (AVR watchdog)
 * Control on stdin, one command per line: "RPM <value>" changes the rotor speed, "QUIT" (or EOF,
 * e.g. the parent died) ends the simulation.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "sim_avr.h"
#include "sim_elf.h"
#include "sim_core.h"
#include "avr_uart.h"
#include "avr_ioport.h"

static avr_t *avr;
static FILE *logf;
static int pty_master = -1, pty_slave = -1;
static volatile sig_atomic_t quit;

/* UART bridge */
static int uart_xoff;
static avr_irq_t *uart_in;
static unsigned char pend[8192];
static size_t pend_len, pend_pos;

/* Hall sensor */
static avr_irq_t *hall_pin;
static double rpm;
static double hall_next;               /* absolute cycle of the next falling edge */
static int hall_low;
static unsigned long hall_gen;         /* bumped on every rpm change / re-arm */

/* Servo log */
static avr_cycle_count_t servo_rise;
static int servo_high;

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static void on_uart_out(avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq; (void)param;
    unsigned char c = (unsigned char)value;
    if (pty_master >= 0) {
        ssize_t r;
        do { r = write(pty_master, &c, 1); } while (r < 0 && errno == EINTR);
    }
}

static void on_xon(avr_irq_t *irq, uint32_t value, void *param) { (void)irq; (void)value; (void)param; uart_xoff = 0; }
static void on_xoff(avr_irq_t *irq, uint32_t value, void *param) { (void)irq; (void)value; (void)param; uart_xoff = 1; }

static void on_servo(avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq; (void)param;
    if (value && !servo_high) {
        servo_rise = avr->cycle;
        servo_high = 1;
    } else if (!value && servo_high) {
        servo_high = 0;
        if (logf) fprintf(logf, "P %llu %llu\n", (unsigned long long)servo_rise, (unsigned long long)avr->cycle);
    }
}

static double hall_period(void) { return 60.0 * (double)avr->frequency / rpm; }

static avr_cycle_count_t hall_tick(avr_t *a, avr_cycle_count_t when, void *param)
{
    (void)a;
    if ((unsigned long)(uintptr_t)param != hall_gen || rpm <= 0) return 0;
    double period = hall_period();
    double width = period / 4 < 16000.0 ? period / 4 : 16000.0;   /* low for min(T/4, 1 ms) */
    if (!hall_low) {
        avr_raise_irq(hall_pin, 0);                              /* falling edge: a revolution */
        hall_low = 1;
        return (avr_cycle_count_t)(hall_next + width + 0.5);
    }
    avr_raise_irq(hall_pin, 1);
    hall_low = 0;
    hall_next += period;
    (void)when;
    return (avr_cycle_count_t)(hall_next + 0.5);
}

static void hall_set(double new_rpm)
{
    rpm = new_rpm;
    hall_gen++;
    hall_low = 0;
    avr_raise_irq(hall_pin, 1);
    if (logf) fprintf(logf, "H %llu %.6f\n", (unsigned long long)avr->cycle, rpm);
    if (rpm > 0) {
        hall_next = (double)avr->cycle + hall_period();
        avr_cycle_timer_register(avr, (avr_cycle_count_t)(hall_period() + 0.5), hall_tick, (void *)(uintptr_t)hall_gen);
    }
}

/* 1 ms heartbeat: an idle MCU never jumps further ahead of the wall clock than this. */
static avr_cycle_count_t hb_last;
static avr_cycle_count_t heartbeat(avr_t *a, avr_cycle_count_t when, void *param)
{
    (void)param;
    hb_last = a->cycle;
    return when + a->frequency / 1000;
}

static void no_sleep(avr_t *a, avr_cycle_count_t howlong) { (void)a; (void)howlong; }

static void open_pty(void)
{
    pty_master = posix_openpt(O_RDWR | O_NOCTTY);
    if (pty_master < 0 || grantpt(pty_master) || unlockpt(pty_master)) { perror("mfmrig-sim: pty"); exit(2); }
    const char *name = ptsname(pty_master);
    pty_slave = open(name, O_RDWR | O_NOCTTY);      /* kept open: the pty survives client reconnects */
    struct termios t;
    tcgetattr(pty_slave, &t);
    cfmakeraw(&t);
    cfsetispeed(&t, B115200);
    cfsetospeed(&t, B115200);
    tcsetattr(pty_slave, TCSANOW, &t);
    fcntl(pty_master, F_SETFL, fcntl(pty_master, F_GETFL) | O_NONBLOCK);
    printf("PTY %s\n", name);
    fflush(stdout);
}

static void control_line(char *s)
{
    double v;
    if (!strncmp(s, "QUIT", 4)) quit = 1;
    else if (sscanf(s, "RPM %lf", &v) == 1 && v >= 0) hall_set(v);
    else fprintf(stderr, "mfmrig-sim: unknown control line: %s\n", s);
}

static void read_control(void)
{
    static char buf[256];
    static size_t n;
    for (int tries = 0; tries < 4; tries++) {              /* bounded: never starve the simulation */
        ssize_t r = read(0, buf + n, sizeof buf - 1 - n);
        if (r == 0) { quit = 1; return; }
        if (r < 0) return;
        n += (size_t)r;
        buf[n] = 0;
        char *nl;
        while ((nl = strchr(buf, '\n'))) {
            *nl = 0;
            control_line(buf);
            memmove(buf, nl + 1, n - (size_t)(nl + 1 - buf) + 1);
            n -= (size_t)(nl + 1 - buf);
        }
        if (n >= sizeof buf - 1) n = 0;
    }
}

static void read_pty(void)
{
    if (pend_pos == pend_len) pend_pos = pend_len = 0;
    if (pend_len >= sizeof pend) return;
    ssize_t r = read(pty_master, pend + pend_len, sizeof pend - pend_len);
    if (r > 0) pend_len += (size_t)r;
}

static void feed_uart(void)
{
    while (!uart_xoff && pend_pos < pend_len) {
        unsigned char c = pend[pend_pos++];
        if (c == '\n' && logf) fprintf(logf, "N %llu\n", (unsigned long long)avr->cycle);
        avr_raise_irq(uart_in, c);
    }
}

static void on_signal(int sig) { (void)sig; quit = 1; }

int main(int argc, char **argv)
{
    double speed = 1.0, rpm0 = 0;
    const char *logpath = NULL, *elf = NULL;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--rpm") && i + 1 < argc) rpm0 = atof(argv[++i]);
        else if (!strcmp(argv[i], "--speed") && i + 1 < argc) speed = atof(argv[++i]);
        else if (!strcmp(argv[i], "--log") && i + 1 < argc) logpath = argv[++i];
        else if (argv[i][0] != '-' && !elf) elf = argv[i];
        else { fprintf(stderr, "usage: mfmrig-sim [--rpm R] [--speed S] [--log FILE] FIRMWARE.elf\n"); return 2; }
    }
    if (!elf) { fprintf(stderr, "usage: mfmrig-sim [--rpm R] [--speed S] [--log FILE] FIRMWARE.elf\n"); return 2; }
    if (speed < 0 || rpm0 < 0) { fprintf(stderr, "mfmrig-sim: --speed and --rpm must be >= 0\n"); return 2; }

    elf_firmware_t fw;
    memset(&fw, 0, sizeof fw);
    if (elf_read_firmware(elf, &fw)) { fprintf(stderr, "mfmrig-sim: cannot read firmware %s\n", elf); return 2; }
    if (!fw.mmcu[0]) strcpy(fw.mmcu, "atmega328p");   /* the firmware carries no simavr section */
    if (!fw.frequency) fw.frequency = 16000000;
    avr = avr_make_mcu_by_name(fw.mmcu);
    if (!avr) { fprintf(stderr, "mfmrig-sim: unknown MCU %s\n", fw.mmcu); return 2; }
    avr_init(avr);
    avr->log = 1;
    avr_load_firmware(avr, &fw);
    avr->frequency = fw.frequency;
    avr->sleep = no_sleep;                              /* our own throttle below */

    if (logpath) {
        logf = fopen(logpath, "w");
        if (!logf) { perror(logpath); return 2; }
        setvbuf(logf, NULL, _IOLBF, 0);
        fprintf(logf, "F %u\n", avr->frequency);
    }

    uint32_t flags = 0;
    avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
    flags &= ~AVR_UART_FLAG_STDIO;
    avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
    uart_in = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), on_uart_out, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON), on_xon, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF), on_xoff, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), 1), on_servo, NULL);
    hall_pin = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('D'), 2);

    signal(SIGTERM, on_signal);
    signal(SIGINT, on_signal);
    signal(SIGPIPE, SIG_IGN);
    fcntl(0, F_SETFL, fcntl(0, F_GETFL) | O_NONBLOCK);
    open_pty();

    hall_set(rpm0);
    avr_cycle_timer_register(avr, avr->frequency / 1000, heartbeat, NULL);
    hb_last = avr->cycle;
    double t0 = now_s();
    avr_cycle_count_t c0 = avr->cycle;

    while (!quit) {
        /* run 1 ms of simulated time, then serve the pty, the control pipe and the throttle */
        avr_cycle_count_t chunk_end = avr->cycle + avr->frequency / 1000;
        while (avr->cycle < chunk_end) {
            int st = avr_run(avr);
            if (st == cpu_Done || st == cpu_Crashed) {
                fprintf(stderr, "mfmrig-sim: MCU stopped (state %d) at cycle %llu\n", st, (unsigned long long)avr->cycle);
                return 1;
            }
        }
        /* A watchdog reset clears every cycle timer: re-arm ours (the rotor keeps spinning). */
        if (avr->cycle - hb_last > 3 * (avr->frequency / 1000)) {
            if (logf) fprintf(logf, "W %llu\n", (unsigned long long)avr->cycle);
            avr_cycle_timer_register(avr, avr->frequency / 1000, heartbeat, NULL);
            hb_last = avr->cycle;
            hall_set(rpm);
            uart_xoff = 0;
        }
        read_pty();
        read_control();
        feed_uart();
        if (speed > 0) {
            double sim = (double)(avr->cycle - c0) / avr->frequency;
            double wall = (now_s() - t0) * speed;
            if (sim > wall + 0.001) {
                struct pollfd p[2] = {{pty_master, POLLIN, 0}, {0, POLLIN, 0}};
                int ms = (int)((sim - wall) / speed * 1000.0);
                poll(p, 2, ms);
            }
        }
    }
    if (logf) fclose(logf);
    return 0;
}
