/* cli_view.h -- `--view [ADDR:]PORT` of bench, virtual-bench and run: the
 * live console (hydrotherm_view.h) started beside a loop, its URL and token
 * printed on the terminal. */
#ifndef CLI_VIEW_H
#define CLI_VIEW_H

#include <pthread.h>
#include <signal.h>

#include "hydrotherm/hydrotherm.h"

typedef struct cli_view {
  const char* spec;        /* --view's value (NULL: no view)                    */
  int control;             /* --view-control                                    */
  int allow_remote;        /* --allow-remote                                    */
  ht_view_ring* ring;
  ht_view* v;
  double D_fan_m3_rad, D_pump_m3_rad; /* for the hydraulic power at the motors  */
  volatile sig_atomic_t trip;         /* the safe-state button was pressed      */
  volatile sig_atomic_t wd_reset;     /* the watchdog-reset button was pressed  */
  ht_view_ring* tty;       /* the terminal's status line: its own small ring     */
  pthread_t tty_thread;
  volatile int tty_quit;
} cli_view;

#define CLI_VIEW_OPTS(cv)                                                                        \
  {.name = "--view", .kind = CLI_STR, .target = &(cv)->spec, .arg = "[ADDR:]PORT",               \
   .help = "serve the live console (strip charts, faults, jitter) on http://ADDR:PORT/ "         \
           "(ADDR default 127.0.0.1; loopback only unless --allow-remote)"},                      \
  {.name = "--view-control", .kind = CLI_FLAG, .target = &(cv)->control,                          \
   .help = "with --view: a safe-state button and a watchdog reset, each needing the token "      \
           "printed on the terminal (default: read-only)"}

/* Starts the view when cv->spec is set (source: "bench", "virtual bench",
 * "run"); prints its URL (and token) on stderr.  0 ok (or no view), -1
 * reported. */
int cli_view_start(cli_view* cv, const ht_config* c, const char* source, const char* title,
                   const char* controller, const char* params);
/* The bench loop's per-period hook (user: the cli_view). */
void cli_view_bench_period(const ht_bench_period* p, void* user);
/* Pushes a sample (from any one producer thread). */
void cli_view_push(cli_view* cv, const ht_view_sample* s);
void cli_view_stop(cli_view* cv);
/* The one status line on stderr (a terminal), redrawn 4 times a second from
 * the samples of cli_view_bench_period, by a thread of its own (the loop
 * never writes to the terminal).  0 ok, -1 (no thread: no line). */
int cli_view_tty_start(cli_view* cv);
void cli_view_tty_stop(cli_view* cv);

#endif
