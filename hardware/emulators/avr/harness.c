/*
 * harness.c: the topo sketch's firmware on a simulated ATmega328P (an UNO).
 *
 * Runs an ELF in libsimavr at 16 MHz, its UART0 on a pseudo-terminal, and
 * writes a VCD trace of what a logic analyser on the board would see:
 *
 *   D2 .. D19   the digital pins that can carry a servo (1 bit each)
 *   RX, TX      each byte from the host (at the connector) and to the host
 *               (8 bits; one value line per byte, repeats included)
 *   SP          the lowest stack pointer so far (16 bits)
 *   LINK        1 while the serial line is connected, 0 once cut
 *
 * Simulated time is paced to real time (the harness sleeps when it is ahead),
 * so the firmware's millis(), its watchdog and the host's timeouts agree.
 * The first line on stdout is the terminal's path, printed once the firmware
 * has sent its first line (its banner); SIGTERM or SIGINT ends the run,
 * closes the trace and exits 0. A firmware that crashes exits 3.
 *
 * Faults for the tests, on the line between host and board:
 *   --corrupt-rx N   flip one bit in the N-th line from the host (1-based),
 *                    four bytes before its '\n' (the board sees a checksum error)
 *   --corrupt-tx N   garble the checksum of the N-th reply (a line with seq != 0)
 *   --cut-after N    cut the line after the N-th reply (0: from the start):
 *                    nothing reaches the board or the host any more
 *
 * The pty bridge is the harness's own rather than simavr's uart_pty part:
 * uart_pty feeds the UART from a second thread (which would race with the
 * pacing here), prints on stdout and links /tmp/simavr-uart0, which two runs
 * at once would share.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/select.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <simavr/sim_avr.h>
#include <simavr/sim_elf.h>
#include <simavr/sim_irq.h>
#include <simavr/avr_extint.h>
#include <simavr/avr_ioport.h>
#include <simavr/avr_uart.h>

#define FREQUENCY 16000000UL
#define PS_PER_CYCLE (1000000000000ULL / FREQUENCY)
#define SLICE_CYCLES 16000          /* 1 ms of simulated time between polls of the terminal */
#define MAX_LAG_NS 50000000LL       /* further behind real time than this: stop catching up */
#define MAX_FAULTS 16
#define FIRST_PIN 2
#define LAST_PIN 19

static volatile sig_atomic_t quit = 0;
static avr_t *avr;
static FILE *vcd;
static uint64_t vcd_time = UINT64_MAX;
static int master = -1;

/* the line: bytes from the host not yet taken by the UART */
static uint8_t pending[4096];
static size_t pending_head = 0, pending_len = 0;
static int xon = 1;
static avr_irq_t *uart_input;

/* faults */
static long corrupt_rx[MAX_FAULTS], corrupt_tx[MAX_FAULTS];
static int n_corrupt_rx = 0, n_corrupt_tx = 0;
static long cut_after = -1;
static int cut = 0;
static long host_lines = 0, replies = 0;

/* toward the host: one line at a time (so a fault can garble its checksum) */
static char tx_line[256];
static size_t tx_len = 0;
static int banner_seen = 0;
static const char *slave_name;
static int port_out = -1;          /* the real stdout: only the terminal's path goes there */

static int pin_state[LAST_PIN + 1];
static uint16_t sp_min = 0xFFFF;

static void on_signal(int sig) { (void)sig; quit = 1; }

/* The firmware sleeps between interrupts: the main loop paces, not libsimavr's usleep. */
static void no_sleep(avr_t *core, avr_cycle_count_t cycles) { (void)core; (void)cycles; }

/* ---------------------------------------------------------------- trace */
static void vcd_at(void) {
	uint64_t now = avr->cycle * PS_PER_CYCLE;
	if (now != vcd_time) {
		fprintf(vcd, "#%llu\n", (unsigned long long)now);
		vcd_time = now;
	}
}

static void vcd_vector(unsigned value, int bits, char id) {
	char text[20];
	for (int i = 0; i < bits; i++) text[i] = (value >> (bits - 1 - i)) & 1 ? '1' : '0';
	text[bits] = '\0';
	fprintf(vcd, "b%s %c\n", text, id);
}

static char pin_id(int pin) { return (char)('A' + pin); }

static void trace_byte(uint8_t byte, char id) {
	if (!vcd) return;
	vcd_at();
	vcd_vector(byte, 8, id);
}

static void trace_header(void) {
	fprintf(vcd, "$version topo simavr harness $end\n$timescale 1 ps $end\n$scope module uno $end\n");
	for (int pin = FIRST_PIN; pin <= LAST_PIN; pin++)
		fprintf(vcd, "$var wire 1 %c D%d $end\n", pin_id(pin), pin);
	fprintf(vcd, "$var wire 8 r RX $end\n$var wire 8 t TX $end\n$var wire 16 s SP $end\n"
	             "$var wire 1 l LINK $end\n$upscope $end\n$enddefinitions $end\n#0\n$dumpvars\n");
	for (int pin = FIRST_PIN; pin <= LAST_PIN; pin++) fprintf(vcd, "z%c\n", pin_id(pin));
	fprintf(vcd, "%dl\n$end\n", cut ? 0 : 1);
	vcd_time = 0;
}

static void on_pin(struct avr_irq_t *irq, uint32_t value, void *param) {
	(void)irq;
	int pin = (int)(intptr_t)param;
	if (pin_state[pin] == (int)value) return;
	pin_state[pin] = (int)value;
	if (!vcd) return;
	vcd_at();
	fprintf(vcd, "%d%c\n", value ? 1 : 0, pin_id(pin));
}

static void cut_line(void) {
	cut = 1;
	if (vcd) { vcd_at(); fprintf(vcd, "0l\n"); }
}

/* ---------------------------------------------------------------- the line */
static int listed(const long *list, int n, long value) {
	for (int i = 0; i < n; i++) if (list[i] == value) return 1;
	return 0;
}

static void feed_uart(void) {
	while (xon && pending_len > 0 && !cut) {
		uint8_t byte = pending[pending_head];
		pending_head = (pending_head + 1) % sizeof pending;
		pending_len--;
		avr_raise_irq(uart_input, byte);     /* may call on_xoff */
	}
}

static void on_xon(struct avr_irq_t *irq, uint32_t value, void *param) {
	(void)irq; (void)value; (void)param;
	xon = 1;
	feed_uart();
}

static void on_xoff(struct avr_irq_t *irq, uint32_t value, void *param) {
	(void)irq; (void)value; (void)param;
	xon = 0;
}

static void flush_tx_line(void) {
	if (tx_len == 0) return;
	int ends_line = tx_line[tx_len - 1] == '\n';
	int is_reply = ends_line && !(tx_len >= 3 && tx_line[0] == '$' && tx_line[1] == '0' && tx_line[2] == ',');
	if (is_reply) replies++;
	if (is_reply && listed(corrupt_tx, n_corrupt_tx, replies) && tx_len >= 4) {
		int zeros = tx_line[tx_len - 3] == '0' && tx_line[tx_len - 2] == '0';
		tx_line[tx_len - 3] = tx_line[tx_len - 2] = zeros ? '1' : '0';
	}
	if (!cut) {
		ssize_t done = write(master, tx_line, tx_len);   /* nobody reading and the buffer full: dropped, as on a wire */
		(void)done;
	}
	tx_len = 0;
	if (ends_line && !banner_seen) {        /* the banner is out: the board is up */
		banner_seen = 1;
		dprintf(port_out, "%s\n", slave_name);
	}
	if (is_reply && cut_after >= 0 && replies >= cut_after && !cut) cut_line();
}

static void on_uart_output(struct avr_irq_t *irq, uint32_t value, void *param) {
	(void)irq; (void)param;
	trace_byte((uint8_t)value, 't');
	tx_line[tx_len++] = (char)value;
	if (value == '\n' || tx_len == sizeof tx_line) flush_tx_line();
}

static void read_host(void) {
	uint8_t chunk[512];
	size_t room = cut ? sizeof chunk : sizeof pending - pending_len;   /* the rest waits in the terminal */
	if (room == 0) return;
	ssize_t got = read(master, chunk, room < sizeof chunk ? room : sizeof chunk);
	if (got <= 0) return;
	for (ssize_t i = 0; i < got; i++) {
		trace_byte(chunk[i], 'r');
		if (chunk[i] != '\n') continue;
		host_lines++;
		if (listed(corrupt_rx, n_corrupt_rx, host_lines)) {
			if (i >= 4) chunk[i - 4] ^= 0x01;
			else if (pending_len + i >= 4)
				pending[(pending_head + pending_len + i - 4) % sizeof pending] ^= 0x01;
		}
	}
	if (cut) return;
	for (ssize_t i = 0; i < got; i++) {
		pending[(pending_head + pending_len) % sizeof pending] = chunk[i];
		pending_len++;
	}
	feed_uart();
}

static int open_terminal(void) {
	master = posix_openpt(O_RDWR | O_NOCTTY);
	if (master < 0 || grantpt(master) < 0 || unlockpt(master) < 0) return -1;
	slave_name = ptsname(master);
	if (!slave_name) return -1;
	/* Hold the slave open: the terminal then survives the host closing and
	   opening it again, and the board's bytes wait for it as they would in a
	   USB-serial chip. */
	int slave = open(slave_name, O_RDWR | O_NOCTTY);
	if (slave < 0) return -1;
	struct termios tio;
	tcgetattr(slave, &tio);
	cfmakeraw(&tio);
	cfsetispeed(&tio, B115200);
	cfsetospeed(&tio, B115200);
	tcsetattr(slave, TCSANOW, &tio);
	fcntl(master, F_SETFL, fcntl(master, F_GETFL) | O_NONBLOCK);
	return 0;
}

/* ---------------------------------------------------------------- main */
static int64_t now_ns(void) {
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

static void usage(void) {
	fprintf(stderr, "usage: harness --firmware ELF [--vcd FILE] [--corrupt-rx N]... [--corrupt-tx N]... "
	                "[--cut-after N]\n");
	exit(2);
}

static long number(const char *text) {
	char *end;
	long value = strtol(text, &end, 10);
	if (*text == '\0' || *end != '\0' || value < 0) usage();
	return value;
}

int main(int argc, char **argv) {
	const char *firmware_path = NULL, *vcd_path = NULL;
	for (int i = 1; i < argc; i++) {
		if (i + 1 >= argc) usage();
		if (strcmp(argv[i], "--firmware") == 0) firmware_path = argv[++i];
		else if (strcmp(argv[i], "--vcd") == 0) vcd_path = argv[++i];
		else if (strcmp(argv[i], "--corrupt-rx") == 0 && n_corrupt_rx < MAX_FAULTS) corrupt_rx[n_corrupt_rx++] = number(argv[++i]);
		else if (strcmp(argv[i], "--corrupt-tx") == 0 && n_corrupt_tx < MAX_FAULTS) corrupt_tx[n_corrupt_tx++] = number(argv[++i]);
		else if (strcmp(argv[i], "--cut-after") == 0) cut_after = number(argv[++i]);
		else usage();
	}
	if (!firmware_path) usage();
	/* libsimavr reports on stdout: send that to stderr, keep stdout for the path. */
	fflush(stdout);
	port_out = dup(1);
	dup2(2, 1);
	if (cut_after == 0) cut = 1;

	/* elf_firmware_t ends with the symbol table when libsimavr has it: leave room. */
	static union { elf_firmware_t f; char room[sizeof(elf_firmware_t) + 1024]; } image;
	if (elf_read_firmware(firmware_path, &image.f) != 0) {
		fprintf(stderr, "harness: cannot read the firmware %s\n", firmware_path);
		return 2;
	}
	strcpy(image.f.mmcu, "atmega328p");
	image.f.frequency = FREQUENCY;
	avr = avr_make_mcu_by_name(image.f.mmcu);
	if (!avr) {
		fprintf(stderr, "harness: libsimavr has no atmega328p\n");
		return 2;
	}
	avr_init(avr);
	avr_load_firmware(avr, &image.f);
	avr->frequency = FREQUENCY;
	avr->log = 1;
	avr->sleep = no_sleep;

	if (open_terminal() != 0) {
		fprintf(stderr, "harness: cannot open a pseudo-terminal: %s\n", strerror(errno));
		return 2;
	}
	if (vcd_path) {
		vcd = fopen(vcd_path, "w");
		if (!vcd) {
			fprintf(stderr, "harness: cannot write %s: %s\n", vcd_path, strerror(errno));
			return 2;
		}
		trace_header();
	}

	/* The servo pins 2 and 3 are INT0 and INT1: libsimavr polls a low pin every
	   few cycles for a level interrupt the firmware never enables. */
	avr_extint_set_strict_lvl_trig(avr, EXTINT_IRQ_OUT_INT0, 0);
	avr_extint_set_strict_lvl_trig(avr, EXTINT_IRQ_OUT_INT1, 0);

	uint32_t flags = 0;
	avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
	flags &= ~(AVR_UART_FLAG_STDIO | AVR_UART_FLAG_POLL_SLEEP);
	avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
	uart_input = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
	avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), on_uart_output, NULL);
	avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON), on_xon, NULL);
	avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF), on_xoff, NULL);
	for (int pin = FIRST_PIN; pin <= LAST_PIN; pin++) {
		char port = pin < 8 ? 'D' : pin < 14 ? 'B' : 'C';
		int bit = pin < 8 ? pin : pin < 14 ? pin - 8 : pin - 14;
		pin_state[pin] = -1;
		avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(port), bit), on_pin, (void *)(intptr_t)pin);
	}

	struct sigaction action;
	memset(&action, 0, sizeof action);
	action.sa_handler = on_signal;
	sigaction(SIGTERM, &action, NULL);
	sigaction(SIGINT, &action, NULL);
	signal(SIGPIPE, SIG_IGN);

	int status = 0;
	int64_t start = now_ns();
	avr_cycle_count_t sim_start = avr->cycle, next_poll = avr->cycle;
	int64_t last_flush = start;
	while (!quit) {
		int state = avr_run(avr);
		uint16_t sp = (uint16_t)(avr->data[R_SPL] | (avr->data[R_SPH] << 8));
		if (sp < sp_min) {
			sp_min = sp;
			if (vcd) { vcd_at(); vcd_vector(sp, 16, 's'); }
		}
		if (state == cpu_Done || state == cpu_Crashed) {
			fprintf(stderr, "harness: the firmware %s at pc 0x%04x\n",
			        state == cpu_Crashed ? "crashed" : "stopped", (unsigned)avr->pc);
			status = 3;
			break;
		}
		if (avr->cycle < next_poll) continue;
		next_poll = avr->cycle + SLICE_CYCLES;
		int64_t sim_ns = (int64_t)((avr->cycle - sim_start) * 1000 / (FREQUENCY / 1000000));
		int64_t wall = now_ns();
		int64_t ahead = sim_ns - (wall - start);
		if (ahead < -MAX_LAG_NS) start = wall - sim_ns;        /* slow host: no burst to catch up */
		fd_set readable;
		FD_ZERO(&readable);
		FD_SET(master, &readable);
		struct timeval wait = { 0, ahead > 0 ? (suseconds_t)(ahead < 100000000LL ? ahead / 1000 : 100000) : 0 };
		if (select(master + 1, &readable, NULL, NULL, &wait) > 0) read_host();
		if (!banner_seen && sim_ns > 1000000000LL) {         /* a firmware without a banner still gets its port */
			banner_seen = 1;
			dprintf(port_out, "%s\n", slave_name);
		}
		if (vcd && wall - last_flush > 10000000LL) {
			fflush(vcd);
			last_flush = wall;
		}
	}
	if (vcd) {
		vcd_at();
		fclose(vcd);
	}
	return status;
}
