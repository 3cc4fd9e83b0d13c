/* clock_shift: LD_PRELOAD into one process to shift its wall clock, for tests of
 * trucks whose clocks disagree. CLOCK_MONOTONIC, CLOCK_BOOTTIME and every other clock
 * are left alone.
 *
 *   CONVOY_CLOCK_SHIFT=OFFSET_S        shifted by OFFSET_S seconds from the first call
 *   CONVOY_CLOCK_SHIFT=OFFSET_S@T_S    unshifted until T_S s of CLOCK_MONOTONIC after
 *                                      the library was initialised, shifted afterwards
 *                                      (a clock step, as NTP makes one)
 *
 * OFFSET_S may be negative and fractional (-0.3, 10, 0.3@5); at most 9 decimals. A
 * malformed or missing value prints one line naming the variable and the value on
 * stderr and ends the process with exit code 2 at once: a test must never run
 * unshifted by mistake.
 *
 * Shifted: clock_gettime (CLOCK_REALTIME, CLOCK_REALTIME_COARSE), gettimeofday, time,
 * timespec_get (TIME_UTC). Calls made inside glibc (its own __clock_gettime) and raw
 * syscalls are not seen.
 *
 * And pthread_cond_timedwait on a CLOCK_REALTIME condition variable: its deadline is
 * taken on the shifted clock, as on a host whose clock is off. Cyclone DDS waits so
 * (ddsrt_cond_waitfor: dds_time() + the timeout): unshifted by the kernel, every wait of
 * its event and delivery threads took OFFSET_S longer, or returned at once for a
 * negative shift. Other absolute CLOCK_REALTIME timeouts (pthread_cond_clockwait,
 * clock_nanosleep TIMER_ABSTIME, sem_timedwait, pthread_mutex_timedlock, timerfd) are
 * not translated. See tests/README.md.
 *
 * No allocation, no stdio: this may run before the process's own constructors, and
 * inside any of them. The real functions come from dlsym(RTLD_NEXT); until they are
 * known (or if dlsym finds none) the clock is read with the clock_gettime system call. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <pthread.h>
#include <sched.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/syscall.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>

#define VAR "CONVOY_CLOCK_SHIFT"
#define NS_PER_S 1000000000LL
/* |OFFSET_S| and T_S up to about 31 years: enough for any test, far from overflow. */
#define MAX_SECONDS 1000000000LL

typedef int (*clock_gettime_fn)(clockid_t, struct timespec*);
typedef int (*gettimeofday_fn)(struct timeval*, void*);
typedef int (*timespec_get_fn)(struct timespec*, int);

static clock_gettime_fn real_clock_gettime;
static gettimeofday_fn real_gettimeofday;
static timespec_get_fn real_timespec_get;

static int64_t offset_ns;     /* the shift */
static int64_t step_mono_ns;  /* CLOCK_MONOTONIC from which it applies (0: always) */
static int state;             /* 0 not yet, 1 being initialised, 2 ready */

static int raw_clock_gettime(clockid_t clock, struct timespec* ts) {
  return (int)syscall(SYS_clock_gettime, clock, ts);
}

static int call_clock_gettime(clockid_t clock, struct timespec* ts) {
  const clock_gettime_fn f = __atomic_load_n(&real_clock_gettime, __ATOMIC_ACQUIRE);
  return f ? f(clock, ts) : raw_clock_gettime(clock, ts);
}

static void say(const char* s) {
  size_t n = strlen(s);
  while (n > 0) {
    const ssize_t w = write(2, s, n);
    if (w <= 0) return;
    s += w;
    n -= (size_t)w;
  }
}

static void refuse(const char* value, const char* why) {
  say("clock_shift: " VAR);
  if (value) {
    say("='");
    say(value);
    say("'");
  }
  say(": ");
  say(why);
  say("; expected OFFSET_S or OFFSET_S@T_S (seconds, e.g. -0.3, 10, 0.3@5)\n");
  _exit(2);
}

/* [+-]?digits[.digits] or [+-]?.digits, at most 9 decimals, up to MAX_SECONDS; into
 * nanoseconds. Returns the first character after the number, or NULL if malformed. */
static const char* parse_seconds(const char* s, int allow_sign, int64_t* ns) {
  int negative = 0;
  if (allow_sign && (*s == '-' || *s == '+')) negative = *s++ == '-';
  int64_t whole = 0, frac = 0;
  int digits = 0, decimals = 0;
  for (; *s >= '0' && *s <= '9'; ++s, ++digits) {
    whole = whole * 10 + (*s - '0');
    if (whole > MAX_SECONDS) return NULL;
  }
  if (*s == '.') {
    for (++s; *s >= '0' && *s <= '9'; ++s, ++decimals) {
      if (decimals == 9) return NULL;
      frac = frac * 10 + (*s - '0');
    }
    if (decimals == 0) return NULL;
  }
  if (digits == 0 && decimals == 0) return NULL;
  for (int k = decimals; k < 9; ++k) frac *= 10;
  *ns = (whole * NS_PER_S + frac) * (negative ? -1 : 1);
  return s;
}

/* The next definition of `name` (glibc's) into the function pointer at `fn`; NULL if
 * there is none. A copy of the bits: ISO C has no cast from void* to a function. */
static void resolve(const char* name, void* fn, size_t size) {
  void* p = dlsym(RTLD_NEXT, name);
  memcpy(fn, &p, size);
}

static void configure(void) {
  const char* v = getenv(VAR);
  if (v == NULL) refuse(v, "not set, though the clock shift library is preloaded");
  int64_t offset = 0, at = 0;
  const char* rest = parse_seconds(v, 1, &offset);
  if (rest == NULL) refuse(v, "OFFSET_S is not a number of seconds");
  if (*rest == '@') {
    rest = parse_seconds(rest + 1, 0, &at);
    if (rest == NULL) refuse(v, "T_S after '@' is not a number of seconds >= 0");
  }
  if (*rest != '\0') refuse(v, "unexpected characters after the number");

  struct timespec now;
  if (raw_clock_gettime(CLOCK_MONOTONIC, &now) != 0) refuse(v, "CLOCK_MONOTONIC cannot be read");
  offset_ns = offset;
  step_mono_ns = at > 0 ? (int64_t)now.tv_sec * NS_PER_S + now.tv_nsec + at : 0;

  gettimeofday_fn g;
  timespec_get_fn t;
  clock_gettime_fn c;
  resolve("gettimeofday", &g, sizeof g);
  resolve("timespec_get", &t, sizeof t);
  resolve("clock_gettime", &c, sizeof c);
  __atomic_store_n(&real_gettimeofday, g, __ATOMIC_RELEASE);
  __atomic_store_n(&real_timespec_get, t, __ATOMIC_RELEASE);
  __atomic_store_n(&real_clock_gettime, c, __ATOMIC_RELEASE);
}

/* Once, by whoever comes first: the constructor or a call from an earlier constructor.
 * Nothing in configure() reads a clock through the functions below. */
static void ensure_ready(void) {
  if (__atomic_load_n(&state, __ATOMIC_ACQUIRE) == 2) return;
  int expected = 0;
  if (__atomic_compare_exchange_n(&state, &expected, 1, 0, __ATOMIC_ACQ_REL, __ATOMIC_ACQUIRE)) {
    configure();
    __atomic_store_n(&state, 2, __ATOMIC_RELEASE);
    return;
  }
  while (__atomic_load_n(&state, __ATOMIC_ACQUIRE) != 2) sched_yield();  /* another thread configures */
}

__attribute__((constructor)) static void clock_shift_init(void) { ensure_ready(); }

/* The shift now: none before the step. */
static int64_t shift_ns(void) {
  ensure_ready();
  if (step_mono_ns == 0) return offset_ns;
  struct timespec now;
  if (call_clock_gettime(CLOCK_MONOTONIC, &now) != 0) return offset_ns;
  return (int64_t)now.tv_sec * NS_PER_S + now.tv_nsec >= step_mono_ns ? offset_ns : 0;
}

static void shift_timespec(struct timespec* ts, int64_t ns) {
  int64_t t = (int64_t)ts->tv_sec * NS_PER_S + ts->tv_nsec + ns;
  int64_t sec = t / NS_PER_S, nsec = t % NS_PER_S;
  if (nsec < 0) {
    nsec += NS_PER_S;
    --sec;
  }
  ts->tv_sec = (time_t)sec;
  ts->tv_nsec = (long)nsec;
}

/* CLOCK_REALTIME, shifted. */
static int shifted_realtime(struct timespec* ts) {
  const int64_t shift = shift_ns();
  const int r = call_clock_gettime(CLOCK_REALTIME, ts);
  if (r == 0) shift_timespec(ts, shift);
  return r;
}

int clock_gettime(clockid_t clock, struct timespec* ts) {
  if (clock != CLOCK_REALTIME && clock != CLOCK_REALTIME_COARSE) return call_clock_gettime(clock, ts);
  const int64_t shift = shift_ns();
  const int r = call_clock_gettime(clock, ts);
  if (r == 0) shift_timespec(ts, shift);
  return r;
}

int gettimeofday(struct timeval* tv, void* tz) {
  const int64_t shift = shift_ns();
  const gettimeofday_fn f = __atomic_load_n(&real_gettimeofday, __ATOMIC_ACQUIRE);
  if (f != NULL) {
    const int r = f(tv, tz);
    if (r == 0) {
      struct timespec ts = {tv->tv_sec, tv->tv_usec * 1000L};
      shift_timespec(&ts, shift);
      tv->tv_sec = ts.tv_sec;
      tv->tv_usec = ts.tv_nsec / 1000L;
    }
    return r;
  }
  struct timespec ts;
  if (shifted_realtime(&ts) != 0) return -1;
  tv->tv_sec = ts.tv_sec;
  tv->tv_usec = ts.tv_nsec / 1000L;
  return 0;
}

/* Whole seconds of the coarse clock (as glibc's own time() reads the kernel's), shifted:
 * time() and clock_gettime() then agree on the shifted second. */
time_t time(time_t* out) {
  const int64_t shift = shift_ns();
  struct timespec ts;
  if (call_clock_gettime(CLOCK_REALTIME_COARSE, &ts) != 0) return (time_t)-1;
  shift_timespec(&ts, shift);
  if (out != NULL) *out = ts.tv_sec;
  return ts.tv_sec;
}

/* Which condition variables wait on CLOCK_MONOTONIC: those pthread_cond_init made with
 * an attribute saying so (pthread_condattr_getclock, the public interface; a glibc
 * internal bit was tried first and broke when a glibc update reused it). Others, static
 * initialisers included, are CLOCK_REALTIME. (glibc's bit 1 of __wrefs, read here
 * before, took some CLOCK_REALTIME condition variable of a process with DDS Security for
 * a CLOCK_MONOTONIC one after glibc 2.36-9+deb12u15: a realtime deadline waited for on
 * the monotonic clock never came, and the handshake stalled.) A fixed open-addressing
 * table of their addresses, lock-free; TOMB marks a destroyed one. */
#define MONO_SLOTS 4096u
#define TOMB ((pthread_cond_t*)1)
static pthread_cond_t* mono_conds[MONO_SLOTS];
typedef int (*cond_init_fn)(pthread_cond_t*, const pthread_condattr_t*);
typedef int (*cond_destroy_fn)(pthread_cond_t*);

static size_t mono_slot(const pthread_cond_t* c) {
  uint64_t x = (uint64_t)(uintptr_t)c;
  x ^= x >> 33;
  x *= 0xff51afd7ed558ccdull;
  x ^= x >> 33;
  return (size_t)(x & (MONO_SLOTS - 1u));
}
static int mono_has(const pthread_cond_t* c) {
  for (size_t k = 0, i = mono_slot(c); k < MONO_SLOTS; ++k, i = (i + 1u) & (MONO_SLOTS - 1u)) {
    pthread_cond_t* v = __atomic_load_n(&mono_conds[i], __ATOMIC_ACQUIRE);
    if (v == c) return 1;
    if (v == NULL) return 0;
  }
  return 0;
}
static void mono_remove(const pthread_cond_t* c) {
  for (size_t k = 0, i = mono_slot(c); k < MONO_SLOTS; ++k, i = (i + 1u) & (MONO_SLOTS - 1u)) {
    pthread_cond_t* v = __atomic_load_n(&mono_conds[i], __ATOMIC_ACQUIRE);
    if (v == NULL) return;
    if (v == c) {
      __atomic_store_n(&mono_conds[i], TOMB, __ATOMIC_RELEASE);
      return;
    }
  }
}
static void mono_add(pthread_cond_t* c) {
  if (mono_has(c)) return;
  for (size_t k = 0, i = mono_slot(c); k < MONO_SLOTS; ++k, i = (i + 1u) & (MONO_SLOTS - 1u)) {
    pthread_cond_t* v = __atomic_load_n(&mono_conds[i], __ATOMIC_ACQUIRE);
    if ((v == NULL || v == TOMB) && __atomic_compare_exchange_n(&mono_conds[i], &v, c, 0, __ATOMIC_ACQ_REL, __ATOMIC_ACQUIRE)) {
      return;
    }
  }
  say("clock_shift: more than 4096 CLOCK_MONOTONIC condition variables at once\n");
  _exit(2);  /* a wait on an unknown one would be shifted wrongly: never run on */
}

int pthread_cond_init(pthread_cond_t* cond, const pthread_condattr_t* attr) {
  cond_init_fn f;
  resolve("pthread_cond_init", &f, sizeof f);
  const int r = f(cond, attr);
  clockid_t clock = CLOCK_REALTIME;
  if (r == 0 && attr != NULL && pthread_condattr_getclock(attr, &clock) == 0 && clock == CLOCK_MONOTONIC) {
    mono_add(cond);
  } else if (r == 0) {
    mono_remove(cond);
  }
  return r;
}

int pthread_cond_destroy(pthread_cond_t* cond) {
  cond_destroy_fn f;
  resolve("pthread_cond_destroy", &f, sizeof f);
  mono_remove(cond);
  return f(cond);
}

/* A CLOCK_REALTIME deadline was computed on the shifted clock: waited for on the
 * kernel's, unshifted. pthread_cond_clockwait is glibc's own (2.30 and later), not
 * interposed here. A deadline with bad nanoseconds goes as it came (EINVAL). */
int pthread_cond_timedwait(pthread_cond_t* cond, pthread_mutex_t* mutex, const struct timespec* abstime) {
  if (mono_has(cond)) return pthread_cond_clockwait(cond, mutex, CLOCK_MONOTONIC, abstime);
  struct timespec t = *abstime;
  if (t.tv_nsec >= 0 && t.tv_nsec < NS_PER_S) shift_timespec(&t, -shift_ns());
  return pthread_cond_clockwait(cond, mutex, CLOCK_REALTIME, &t);
}

int timespec_get(struct timespec* ts, int base) {
  const int64_t shift = shift_ns();
  const timespec_get_fn f = __atomic_load_n(&real_timespec_get, __ATOMIC_ACQUIRE);
  if (f != NULL) {
    const int r = f(ts, base);
    if (r == TIME_UTC) shift_timespec(ts, shift);
    return r;
  }
  if (base != TIME_UTC || call_clock_gettime(CLOCK_REALTIME, ts) != 0) return 0;
  shift_timespec(ts, shift);
  return TIME_UTC;
}
