/* hydrotherm_view.h -- the live bench console: a sample ring the real-time
 * loop writes into and an HTTP server (libmicrohttpd) on its own thread that
 * serves one page with strip charts of what the ring carries.
 *
 * The producer (the control loop, one thread) calls ht_view_ring_push: no
 * allocation, no lock, no system call, bounded time.  The consumer (the
 * view's collector thread) reads at its own pace; a consumer that falls more
 * than the ring's size behind loses the oldest samples, and counts them.
 *
 * The server decimates the samples to about 20 Hz for the page (Server-Sent
 * Events on /events), keeps a 1 Hz history of the last two hours (sent again
 * to every new connection) and the wake-up lateness of the last minute
 * (p50/p99 on the page).  It listens on a loopback address unless
 * allow_remote.  With control, two POST actions (safe state, watchdog reset)
 * need the token the server made (header X-HT-Token) and a Host / Origin of
 * the server's own address; everything else is read-only.
 */
#ifndef HYDROTHERM_VIEW_H
#define HYDROTHERM_VIEW_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "hydrotherm/hydrotherm_base.h"

#ifdef __cplusplus
extern "C" {
#endif

/*------------------------------------------------------------------------------
 * A sample: what one control period shows
 *----------------------------------------------------------------------------*/
enum {
  HT_VIEW_FAULT = 1,      /* the safe state is latched (a fault)               */
  HT_VIEW_LINK_DOWN = 2,  /* the link to the bench is down                     */
  HT_VIEW_WATCHDOG = 4,   /* the bench says its watchdog tripped               */
  HT_VIEW_SENSOR = 8      /* a sensor is out of its range (open thermocouple)  */
};

typedef struct ht_view_sample {
  double t_s;             /* controller time                                   */
  double T_engine_K;      /* engine temperature                                */
  double T_ref_K;         /* reference (NaN: none)                             */
  double T_radiator_K;    /* radiator outlet temperature                       */
  double fan_rpm;         /* fan speed                                         */
  double pump_rpm;        /* pump speed                                        */
  double u_fan_V;         /* fan valve command, 0-10 V                         */
  double u_pump_V;        /* pump valve command, 0-10 V                        */
  double duty_fan;        /* fan poppet duty, 0-1                              */
  double duty_pump;       /* pump poppet duty, 0-1                             */
  double Q_heater_W;      /* heater power                                      */
  double P_hyd_W;         /* hydraulic power at the motors (NaN: not measured) */
  double late_us;         /* wake-up lateness of this period                   */
  double overruns;        /* overruns so far                                   */
  double flags;           /* HT_VIEW_* bits                                    */
  double coils;           /* poppet coil states, bits 0-3                      */
} ht_view_sample;

#define HT_VIEW_NFIELDS 16 /* doubles in an ht_view_sample                      */

/*------------------------------------------------------------------------------
 * The ring: one producer, one consumer, lock-free
 *----------------------------------------------------------------------------*/
typedef struct ht_view_ring ht_view_ring;

/* A ring of 2^log2_n samples (4-20), allocated here; NULL when out of memory. */
ht_view_ring* ht_view_ring_create(int log2_n);
void ht_view_ring_free(ht_view_ring** r);
/* The producer: copies s into the ring, overwriting the oldest sample. */
void ht_view_ring_push(ht_view_ring* r, const ht_view_sample* s);
/* The consumer: the next sample in order into *s; 1 when there was one, 0
 * when the ring is empty.  Samples the producer overwrote before they were
 * read are skipped and added to *lost (may be NULL). */
int ht_view_ring_pop(ht_view_ring* r, ht_view_sample* s, uint64_t* lost);
/* Samples pushed so far. */
uint64_t ht_view_ring_pushed(const ht_view_ring* r);

/*------------------------------------------------------------------------------
 * The server
 *----------------------------------------------------------------------------*/
enum {
  HT_VIEW_ACT_SAFE = 1,          /* the operator asked for the safe state       */
  HT_VIEW_ACT_WATCHDOG_RESET = 2 /* the operator asked for a watchdog reset     */
};

typedef struct ht_view_options {
  const char* host;       /* numeric listen address (NULL: 127.0.0.1)         */
  int port;               /* listen port, 1-65535                              */
  int allow_remote;       /* 1: host may be a non-loopback address             */
  int control;            /* 1: the safe-state and watchdog-reset actions      */
  const char* title;      /* what the page says it shows (scenario, controller) */
  const char* controller; /* the controller's name                             */
  const char* params;     /* the parameter set                                 */
  const char* source;     /* "bench", "virtual bench", "run"                   */
  int max_connections;    /* 0: 16                                             */
  int max_per_ip;         /* 0: 6                                              */
  int timeout_s;          /* close a connection that makes no progress (0: 30) */
  /* an accepted control action (from the server's thread): the caller's flag
   * setter; it must not block */
  void (*on_action)(int action, void* user);
  void* user;
} ht_view_options;

void ht_view_options_default(ht_view_options* o);

typedef struct ht_view ht_view;

/* Starts the server and its collector thread reading ring (borrowed; its one
 * producer is the caller's loop).  HT_EINVAL (a bad or non-loopback address)
 * or HT_EIO (cannot listen: the port in use) with one line in err. */
int ht_view_start(const ht_view_options* o, ht_view_ring* ring, ht_view** v, char* err, size_t n);
/* "http://127.0.0.1:8080/" */
const char* ht_view_url(const ht_view* v);
/* The control token (32 hex digits; "" without control). */
const char* ht_view_token(const ht_view* v);
/* Samples the view lost (the ring overran) so far. */
uint64_t ht_view_lost(const ht_view* v);
/* Stops the threads and frees. */
void ht_view_stop(ht_view** v);

/*------------------------------------------------------------------------------
 * Request policy (no network: what the server decides from a request)
 *----------------------------------------------------------------------------*/
enum {
  HT_VIEW_REQ_PAGE = 1,     /* GET /                                            */
  HT_VIEW_REQ_EVENTS,       /* GET /events                                      */
  HT_VIEW_REQ_ACTION,       /* POST /api/safe-state or /api/watchdog-reset      */
  HT_VIEW_REQ_NOT_FOUND,    /* 404                                              */
  HT_VIEW_REQ_BAD_METHOD,   /* 405                                              */
  HT_VIEW_REQ_FORBIDDEN,    /* 403: no control, a bad token, Host or Origin     */
  HT_VIEW_REQ_TOO_LONG      /* 414                                              */
};

typedef struct ht_view_request {
  const char* method;     /* "GET", "POST", ...                                */
  const char* url;        /* path and query                                    */
  const char* host;       /* Host header (NULL: none)                          */
  const char* origin;     /* Origin header (NULL: none)                        */
  const char* token;      /* X-HT-Token header (NULL: none)                    */
} ht_view_request;

#define HT_VIEW_MAX_URL 256 /* longer URLs are refused (414)                    */

/* What to do with q for a server at self ("127.0.0.1:8080") with token
 * (NULL or "": no control).  *action gets HT_VIEW_ACT_* for an action. */
int ht_view_decide(const ht_view_request* q, const char* self, const char* token, int* action);
/* Equal tokens, in time that does not depend on where they differ. */
int ht_view_token_equal(const char* a, const char* b);

#ifdef __cplusplus
}
#endif
#endif
