// topo_servo.ino: the topo-servo serial protocol, version 1, for Arduino boards.
//
// Flash this sketch (Arduino IDE: open it, choose the board, Upload; or
// arduino-cli compile --fqbn arduino:avr:uno topo_servo && arduino-cli upload ...)
// and drive it with `topo drive FILE --backend arduino --port PORT`.
//
// Frames are ASCII lines "$<seq>,<WORD>[,<arg>]...*<XX>\n" at 115200 baud,
// XX the XOR of the bytes between '$' and '*' (NMEA 0183). Every host frame
// is answered "$<seq>,OK[,data]*XX" or "$<seq>,ERR,<CODE>[,text]*XX":
//
//   HELLO                          -> OK,topo-servo,1,<channels>
//   ATTACH,<ch>,<pin>,<min>,<max>  attach channel ch to a pin with pulse limits (us)
//   DETACH,<ch>                    stop pulses on one channel
//   MOVE,<ch>:<us>[,<ch>:<us>]...  set pulse widths at once (all checked first)
//   WATCHDOG,<ms>                  detach everything after ms without a valid frame (0: off)
//   PING                           feed the watchdog
//   STOP                           detach every channel
//
// Errors: CHECKSUM, SYNTAX (seq 0 when the seq is unreadable), UNKNOWN,
// CHANNEL, RANGE, PIN. A repeated seq is answered again without executing
// again (the host resends after a lost reply); HELLO always executes and
// clears that memory. A single '!' anywhere detaches every channel at once
// ("$0,ESTOP"; a pulse in progress ends at its time, see below). Unsolicited: "$0,READY,topo-servo,1,<channels>" at boot,
// "$0,WATCHDOG" when the watchdog fired.
//
// Safety choices:
// - ATTACH only records the pin and limits; pulses start with the channel's
//   first MOVE, at the commanded width, so a servo never jumps to a default
//   pose that nobody solved.
// - Limits are the ones the AVR Servo library can store (int8 offsets in
//   steps of 4 us from 544 and 2400): min in 36..1056 and max in 1892..2912,
//   each a multiple of 4 away (else ERR,RANGE), so the host checks one rule
//   for this sketch and for StandardFirmata.
// - Pins 0 and 1 are the serial port: refused (ERR,PIN).
// - DETACH, STOP, '!' and the watchdog let a pulse in progress end at its
//   time (at most 2.9 ms) and send no more: a pulse cut short is a short
//   pulse, which a servo would read as a position.
//
// Pulses: the sketch generates them itself, as the Servo library does but
// without it (Debian's archive has no Servo library, and the sketch must
// build from gcc-avr, avr-libc and arduino-core-avr alone). Timer1 runs free
// at 2 ticks per microsecond; its compare-match interrupt raises the pulsing
// channels one after the other, each for its width, and starts a new frame
// every 20 ms (later when the widths of all channels do not fit in 20 ms, as
// the Servo library). The interrupt wakes 32 us before each edge and waits
// for the exact tick, so serial and millis() interrupts that delay it do not
// shift the edges: widths are within a microsecond (the timer counts 0.5 us).

#if !defined(__AVR__)
#error "topo_servo generates servo pulses with the AVR's Timer1: build it for an AVR board (UNO, Nano, Mega)"
#endif

#include <avr/sleep.h>

#define TOPO_NAME "topo-servo"
#define TOPO_VERSION 1
#define TEXT_OF(x) #x
#define TEXT(x) TEXT_OF(x)
#define BAUDRATE 115200
#define CHANNELS 12          // as the Servo library on one 16-bit timer
#define BANNER TOPO_NAME "," TEXT(TOPO_VERSION) "," TEXT(CHANNELS)   // topo-servo,1,12
#define MAX_LINE 120         // bytes from '$' to '\n' included; a '\r' before '\n' does not count
#define MAX_BODY (MAX_LINE - 5)   // a reply's body: the line without '$', '*XX' and '\n'
#define MIN_REFERENCE_US 544      // the Servo library's MIN_PULSE_WIDTH
#define MAX_REFERENCE_US 2400     // and MAX_PULSE_WIDTH

#define TICKS_PER_US 2                  // Timer1 with prescaler 8 at 16 MHz
#define FRAME_TICKS (20000U * TICKS_PER_US)
#define EARLY_TICKS (32 * TICKS_PER_US) // wake this long before an edge
#define GAP_TICKS (50 * TICKS_PER_US)   // least time between a frame's last edge and the next frame

struct Channel {
  int8_t pin;                // -1: not attached
  uint16_t minUs;
  uint16_t maxUs;
  volatile uint8_t *port;    // output register and bit of the pin, once pulsing
  uint8_t mask;
};

static Channel channels[CHANNELS];
static char line[MAX_LINE];               // without '$' and '\n'; one more byte for a '\r'
static uint8_t lineLength = 0;
static bool lineOverflow = false;
static bool inFrame = false;

static uint16_t lastSeq = 0;               // replay memory: seq of the last executed frame
static char lastReply[MAX_BODY + 1];
static unsigned long watchdogMs = 0;
static unsigned long lastValidMs = 0;

// ---------------------------------------------------------------- pulses
// Shared with the interrupt (written by the main code with interrupts off).
static volatile uint8_t *volatile pulsePort[CHANNELS];
static volatile uint8_t pulseMask[CHANNELS];   // 0: not pulsing
static volatile uint16_t pulseTicks[CHANNELS];
// The interrupt's own state.
static int8_t highChannel = -1;            // the channel whose slot this is, -1 between frames
static volatile uint8_t *raisedPort;       // the pin this interrupt raised last, lowered at the next edge
static uint8_t raisedMask;
static uint16_t nextEdge;                  // Timer1 tick of the next edge
static uint16_t frameStart;
static uint32_t frameUsed;                 // ticks of pulses in this frame (12 long ones exceed 16 bits)
static volatile uint8_t noPort;            // the edge's write when there is no channel to switch

ISR(TIMER1_COMPA_vect) {
  int8_t low = highChannel;
  int8_t high = low + 1;
  while (high < CHANNELS && pulseMask[high] == 0) high++;
  volatile uint8_t *lowPort = raisedPort, *highPort = &noPort;
  uint8_t lowMask = raisedMask, highMask = 0;
  if (high < CHANNELS) { highPort = pulsePort[high]; highMask = pulseMask[high]; }
  uint16_t edge = nextEdge;
  while ((int16_t)(TCNT1 - edge) < 0) {}   // the exact tick, whatever delayed this interrupt
  *lowPort &= (uint8_t)~lowMask;
  *highPort |= highMask;
  raisedPort = highPort;
  raisedMask = highMask;
  if (low < 0) {
    frameStart = edge;
    frameUsed = 0;
  }
  if (high < CHANNELS) {
    highChannel = high;
    edge += pulseTicks[high];
    frameUsed += pulseTicks[high];
  } else {
    highChannel = -1;
    if (frameUsed + GAP_TICKS <= FRAME_TICKS) edge = frameStart + FRAME_TICKS;   // Timer1 wraps: 16-bit sums
    else edge += GAP_TICKS;
  }
  nextEdge = edge;
  OCR1A = edge - EARLY_TICKS;
}

static void startPulses() {
  uint8_t oldSREG = SREG;
  cli();
  raisedPort = &noPort;
  raisedMask = 0;
  TCCR1A = 0;                              // normal mode, free running (init() set up PWM)
  TCCR1B = _BV(CS11);                      // prescaler 8
  nextEdge = TCNT1 + FRAME_TICKS / 4;
  OCR1A = nextEdge - EARLY_TICKS;
  TIFR1 = _BV(OCF1A);
  TIMSK1 |= _BV(OCIE1A);
  SREG = oldSREG;
}

// Pulse `width` us on the channel from its next slot on (the first pulse of
// a channel is at the commanded width, never at a default).
static void setPulse(uint8_t ch, uint16_t width) {
  Channel &channel = channels[ch];
  uint8_t oldSREG = SREG;
  cli();
  if (channel.port == NULL) {
    uint8_t port = digitalPinToPort(channel.pin);
    volatile uint8_t *mode = portModeRegister(port);
    channel.port = portOutputRegister(port);
    channel.mask = digitalPinToBitMask(channel.pin);
    if ((*mode & channel.mask) == 0) {     // an input until now: make it a low output
      *channel.port &= (uint8_t)~channel.mask;
      *mode |= channel.mask;
    }                                      // (an output may be in a pulse: leave its level alone)
  }
  pulsePort[ch] = channel.port;
  pulseTicks[ch] = width * TICKS_PER_US;
  pulseMask[ch] = channel.mask;
  SREG = oldSREG;
}

// No pulse after this one. A pulse in progress ends at its time: a pulse cut
// short would be a short pulse, which a servo reads as a position.
static void stopPulse(uint8_t ch) {
  Channel &channel = channels[ch];
  if (channel.port == NULL) return;
  uint8_t oldSREG = SREG;
  cli();
  pulseMask[ch] = 0;
  SREG = oldSREG;
  channel.port = NULL;
}

// ---------------------------------------------------------------- output
static uint8_t xorOf(const char *text, size_t length) {
  uint8_t value = 0;
  for (size_t i = 0; i < length; i++) value ^= (uint8_t)text[i];
  return value;
}

// Send "$<body>*XX\n"; keep a copy of the body in `copy` (for replays) unless NULL.
static void sendBody(const char *body, char *copy) {
  char hex[3];
  uint8_t sum = xorOf(body, strlen(body));
  const char digits[] = "0123456789ABCDEF";
  hex[0] = digits[sum >> 4];
  hex[1] = digits[sum & 0x0F];
  hex[2] = '\0';
  Serial.write('$');
  Serial.print(body);
  Serial.write('*');
  Serial.print(hex);
  Serial.write('\n');
  if (copy != NULL) {
    strncpy(copy, body, MAX_BODY);
    copy[MAX_BODY] = '\0';
  }
}

// Every reply text is a literal kept in flash (PSTR): an UNO's 2 KiB of RAM
// are for the line, the replay memory and the stack.
// Answer a frame that was not executed (or an unsolicited frame, seq 0).
static void reply(uint16_t seq, PGM_P rest) {
  char body[MAX_BODY + 1];
  snprintf_P(body, sizeof body, PSTR("%u,%S"), seq, rest);
  sendBody(body, NULL);
}

// Answer an executed frame, and remember it for a replay.
static void answer(uint16_t seq, PGM_P rest) {
  char body[MAX_BODY + 1];
  snprintf_P(body, sizeof body, PSTR("%u,%S"), seq, rest);
  lastSeq = seq;
  sendBody(body, lastReply);
}

#define REPLY(seq, text) reply(seq, PSTR(text))
#define ANSWER(seq, text) answer(seq, PSTR(text))
#define IS(word, name) (strcmp_P(word, PSTR(name)) == 0)

// ---------------------------------------------------------------- servos
static bool anyAttached() {
  for (uint8_t ch = 0; ch < CHANNELS; ch++)
    if (channels[ch].pin >= 0) return true;
  return false;
}

static void detachChannel(uint8_t ch) {
  stopPulse(ch);
  channels[ch].pin = -1;
}

static void detachAll() {
  for (uint8_t ch = 0; ch < CHANNELS; ch++) detachChannel(ch);
}

static bool storable(long us, long reference) {
  long diff = reference - us;
  return diff % 4 == 0 && diff / 4 >= -128 && diff / 4 <= 127;
}

// ---------------------------------------------------------------- parsing
static bool parseNumber(const char *text, long low, long high, long *out) {
  if (*text == '\0') return false;
  long value = 0;
  for (const char *p = text; *p; p++) {
    if (*p < '0' || *p > '9') return false;
    value = value * 10 + (*p - '0');
    if (value > high) return false;
  }
  if (value < low) return false;
  *out = value;
  return true;
}

// Split `text` at ',' in place; return the number of fields (at most `most`).
static uint8_t splitFields(char *text, char **fields, uint8_t most) {
  uint8_t count = 0;
  fields[count++] = text;
  for (char *p = text; *p && count < most; p++) {
    if (*p == ',') {
      *p = '\0';
      fields[count++] = p + 1;
    }
  }
  return count;
}

static int hexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

// ---------------------------------------------------------------- commands
static void execute(uint16_t seq, char **args, uint8_t count) {
  const char *word = args[0];
  long a, b, c, d;

  if (IS(word, "HELLO")) {
    ANSWER(seq, "OK," BANNER);
    return;
  }
  if (IS(word, "ATTACH")) {
    if (count != 5 || !parseNumber(args[1], 0, 255, &a) || !parseNumber(args[2], 0, 255, &b) ||
        !parseNumber(args[3], 0, 65535, &c) || !parseNumber(args[4], 0, 65535, &d)) {
      ANSWER(seq, "ERR,SYNTAX,ATTACH needs ch pin min max");
      return;
    }
    if (a >= CHANNELS) { ANSWER(seq, "ERR,CHANNEL,no such channel"); return; }
    if (b < 2 || b >= NUM_DIGITAL_PINS) { ANSWER(seq, "ERR,PIN,not a servo pin"); return; }
    for (uint8_t ch = 0; ch < CHANNELS; ch++) {
      if (ch != a && channels[ch].pin == b) { ANSWER(seq, "ERR,PIN,pin in use"); return; }
    }
    if (!(c < d) || !storable(c, MIN_REFERENCE_US) || !storable(d, MAX_REFERENCE_US)) {
      ANSWER(seq, "ERR,RANGE,limits must be min 36..1056 and max 1892..2912 in steps of 4 us");
      return;
    }
    detachChannel(a);
    channels[a].pin = (int8_t)b;
    channels[a].minUs = (uint16_t)c;
    channels[a].maxUs = (uint16_t)d;
    ANSWER(seq, "OK");
    return;
  }
  if (IS(word, "DETACH")) {
    if (count != 2 || !parseNumber(args[1], 0, 255, &a)) { ANSWER(seq, "ERR,SYNTAX,DETACH needs ch"); return; }
    if (a >= CHANNELS || channels[a].pin < 0) { ANSWER(seq, "ERR,CHANNEL,not attached"); return; }
    detachChannel(a);
    ANSWER(seq, "OK");
    return;
  }
  if (IS(word, "MOVE")) {
    uint8_t chs[CHANNELS];
    uint16_t widths[CHANNELS];
    uint8_t n = 0;
    if (count < 2 || count - 1 > CHANNELS) { ANSWER(seq, "ERR,SYNTAX,MOVE needs ch:us"); return; }
    for (uint8_t i = 1; i < count; i++) {
      char *colon = strchr(args[i], ':');
      if (colon == NULL) { ANSWER(seq, "ERR,SYNTAX,MOVE needs ch:us"); return; }
      *colon = '\0';
      if (!parseNumber(args[i], 0, 255, &a) || !parseNumber(colon + 1, 0, 65535, &b)) {
        ANSWER(seq, "ERR,SYNTAX,MOVE needs ch:us");
        return;
      }
      if (a >= CHANNELS || channels[a].pin < 0) { ANSWER(seq, "ERR,CHANNEL,not attached"); return; }
      if (b < channels[a].minUs || b > channels[a].maxUs) { ANSWER(seq, "ERR,RANGE,outside the limits"); return; }
      chs[n] = (uint8_t)a;
      widths[n] = (uint16_t)b;
      n++;
    }
    // Everything checked: now move all at once.
    for (uint8_t i = 0; i < n; i++) setPulse(chs[i], widths[i]);
    ANSWER(seq, "OK");
    return;
  }
  if (IS(word, "WATCHDOG")) {
    if (count != 2 || !parseNumber(args[1], 0, 600000L, &a)) { ANSWER(seq, "ERR,SYNTAX,WATCHDOG needs ms"); return; }
    watchdogMs = (unsigned long)a;
    ANSWER(seq, "OK");
    return;
  }
  if (IS(word, "PING")) { ANSWER(seq, "OK"); return; }
  if (IS(word, "STOP")) { detachAll(); ANSWER(seq, "OK"); return; }
  ANSWER(seq, "ERR,UNKNOWN");
}

static void handleLine() {
  if (lineLength > 0 && line[lineLength - 1] == '\r') lineLength--;
  line[lineLength] = '\0';
  if (lineOverflow || lineLength < 4 || line[lineLength - 3] != '*') {
    REPLY(0, "ERR,SYNTAX,not a frame");
    return;
  }
  char *body = line;                     // '$' already dropped
  size_t bodyLength = lineLength - 3;
  int high = hexValue(line[lineLength - 2]), low = hexValue(line[lineLength - 1]);
  body[bodyLength] = '\0';

  long seqValue = 0;
  bool seqOk = true;
  char *comma = strchr(body, ',');
  if (comma == NULL) {
    seqOk = false;
  } else {
    *comma = '\0';
    seqOk = parseNumber(body, 1, 65535, &seqValue);
    *comma = ',';
  }
  uint16_t seq = seqOk ? (uint16_t)seqValue : 0;
  if (high < 0 || low < 0 || xorOf(body, bodyLength) != (uint8_t)(high * 16 + low)) {
    REPLY(seq, "ERR,CHECKSUM");
    return;
  }
  if (!seqOk || comma[1] == '\0') {
    REPLY(0, "ERR,SYNTAX,no seq or word");
    return;
  }
  lastValidMs = millis();
  char *args[CHANNELS + 2];
  uint8_t count = splitFields(comma + 1, args, CHANNELS + 2);
  if (IS(args[0], "HELLO")) {
    lastSeq = 0;
  } else if (seq == lastSeq) {
    sendBody(lastReply, NULL);           // the host lost our reply: answer again, do nothing again
    return;
  }
  execute(seq, args, count);
}

// ---------------------------------------------------------------- Arduino
void setup() {
  for (uint8_t ch = 0; ch < CHANNELS; ch++) {
    channels[ch].pin = -1;
    channels[ch].port = NULL;
  }
  TCCR2A = 0;                              // Timer2 (PWM on pins 3 and 11) is unused: stop it
  TCCR2B = 0;
  startPulses();
  Serial.begin(BAUDRATE);
  REPLY(0, "READY," BANNER);
  lastValidMs = millis();
}

void loop() {
  while (Serial.available() > 0) {
    char c = (char)Serial.read();
    if (c == '!') {                      // emergency stop: anywhere, at once
      detachAll();
      inFrame = false;
      lineLength = 0;
      lineOverflow = false;
      REPLY(0, "ESTOP");
      continue;
    }
    if (c == '$') {                      // a new frame starts; drop any partial one
      inFrame = true;
      lineLength = 0;
      lineOverflow = false;
      continue;
    }
    if (!inFrame) continue;              // noise between frames
    if (c == '\n') {
      inFrame = false;
      handleLine();
      lineLength = 0;
      lineOverflow = false;
      continue;
    }
    // Room for 118 bytes between '$' and '\n', and a '\r' after them.
    if (lineLength < MAX_LINE - 2 || (c == '\r' && lineLength == MAX_LINE - 2)) line[lineLength++] = c;
    else lineOverflow = true;
  }
  if (watchdogMs != 0 && anyAttached() && millis() - lastValidMs > watchdogMs) {
    detachAll();
    REPLY(0, "WATCHDOG");
  }
  // Nothing to do before the next interrupt (a byte, the millis() tick, a
  // pulse edge): idle until then. Timers and the UART keep running.
  set_sleep_mode(SLEEP_MODE_IDLE);
  sleep_mode();
}
