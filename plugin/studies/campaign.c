/* campaign.c -- the servo-valve tests 1-10 of Frick (2007), Table 4.3, and the
 * poppet-valve tests 11-20, Table 4.4, from examples/thesis/testNN.yaml; the
 * thesis's measured e_ss, e_max and P_avg live here, once.
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hydrotherm/hydrotherm_studies.h"
#include "hydrotherm/hydrotherm_config_yaml.h"
#include "ht_base.h"

/* Tables 4.3 and 4.4: scenario and the bench's measured results. */
static const ht_thesis_test k_tests[HT_THESIS_TESTS] = {
    {1, 0, 0, 12, 0, 0, 0.15, 4.8, 159.13},  {2, 0, 1, 12, 0, 0, 1.20, 4.1, 160.47},
    {3, 0, 0, 8, 1, 0, 0.17, 3.9, 82.18},    {4, 0, 1, 8, 1, 0, 1.30, 3.0, 95.15},
    {5, 0, 0, 12, 0, 1, 0.20, 4.7, 111.18},  {6, 0, 1, 12, 0, 1, 1.20, 4.0, 134.15},
    {7, 0, 0, 8, 1, 1, 0.20, 3.6, 79.94},    {8, 0, 1, 8, 1, 1, 1.20, 3.4, 84.26},
    {9, 0, 0, 8, 0, 0, 0.18, 3.4, 57.64},    {10, 0, 1, 8, 0, 0, 1.20, 4.3, 72.18},
    {11, 1, 0, 12, 0, 0, 0.19, 3.8, 122.52}, {12, 1, 1, 12, 0, 0, 2.20, 4.1, 127.89},
    {13, 1, 0, 8, 1, 0, 2.42, 2.5, 74.64},   {14, 1, 1, 8, 1, 0, 3.40, 4.6, 100.07},
    {15, 1, 0, 12, 0, 1, 0.40, 3.8, 93.36},  {16, 1, 1, 12, 0, 1, 2.42, 4.6, 113.12},
    {17, 1, 0, 8, 1, 1, 2.40, 2.6, 69.35},   {18, 1, 1, 8, 1, 1, 3.37, 3.6, 88.29},
    {19, 1, 0, 8, 0, 0, 2.48, 2.5, 65.85},   {20, 1, 1, 8, 0, 0, 3.47, 3.6, 83.74}};

const ht_thesis_test* ht_thesis_tests(void) { return k_tests; }

const ht_thesis_test* ht_thesis_test_find(int no) {
  return no >= 1 && no <= HT_THESIS_TESTS ? &k_tests[no - 1] : NULL;
}

/* Parses "1-10", "2,4,6", "1-3,9" into want[1..HT_THESIS_TESTS]; 0 ok. */
static int parse_tests(const char* s, int* want) {
  memset(want, 0, sizeof(int) * (HT_THESIS_TESTS + 1));
  const char* p = s;
  int any = 0;
  while (*p) {
    char* end;
    long a = strtol(p, &end, 10), b;
    if (end == p) return -1;
    p = end;
    b = a;
    if (*p == '-') {
      ++p;
      b = strtol(p, &end, 10);
      if (end == p) return -1;
      p = end;
    }
    if (a < 1 || b > HT_THESIS_TESTS || a > b) return -1;
    for (long t = a; t <= b; ++t) want[t] = any = 1;
    if (*p == ',')
      ++p;
    else if (*p)
      return -1;
  }
  return any ? 0 : -1;
}

int ht_campaign_select(const char* tests, const char* valves, int want[HT_THESIS_TESTS + 1],
                       char* err, size_t errlen) {
  if (!tests) {
    const char* v = valves ? valves : "servo";
    tests = !strcmp(v, "servo") ? "1-10" : !strcmp(v, "poppet") ? "11-20"
            : !strcmp(v, "all") ? "1-20" : NULL;
    if (!tests) {
      ht_format_error(err, errlen, "--valves '%s': expected servo, poppet or all", v);
      return HT_EINVAL;
    }
  }
  if (parse_tests(tests, want)) {
    ht_format_error(err, errlen,
                    "--tests '%s': expected test numbers 1-20 as a list or ranges, e.g. 1-10 or 2,4,6",
                    tests);
    return HT_EINVAL;
  }
  return HT_OK;
}

int ht_campaign_prepare(const ht_campaign_options* o, ht_campaign_item* items, char* err,
                        size_t errlen) {
  if (!o->examples_dir || !o->want) {
    ht_format_error(err, errlen, "campaign: no scenario directory or no tests");
    return HT_EINVAL;
  }
  int n = 0;
  for (int t = 1; t <= HT_THESIS_TESTS; ++t) {
    if (!o->want[t]) continue;
    ht_campaign_item* it = &items[n];
    memset(it, 0, sizeof *it);
    it->test = &k_tests[t - 1];
    const int k = snprintf(it->yaml, sizeof it->yaml, "%s/test%02d.yaml", o->examples_dir, t);
    if (k < 0 || (size_t)k >= sizeof it->yaml) {
      ht_format_error(err, errlen, "--out or --examples: path too long");
      return HT_EINVAL;
    }
    /* the scenario with the overlay and the sets, before any run */
    ht_config* c = ht_config_create();
    if (!c) {
      ht_format_error(err, errlen, "out of memory");
      return HT_ENOMEM;
    }
    char e[1024];
    int rc = ht_config_load_yaml(c, it->yaml, e, sizeof e);
    if (rc != HT_OK)
      ht_format_error(err, errlen, "%s", e);
    else
      rc = ht_study_overlay(c, o->params_path, o->sets, o->nsets, err, errlen);
    ht_config_free(&c);
    if (rc != HT_OK) return rc;
    ++n;
  }
  return n;
}

typedef struct campaign_job {
  const ht_campaign_options* o;
  ht_campaign_item* items;
} campaign_job;

static void campaign_work(long k, void* ctx) {
  campaign_job* j = ctx;
  ht_campaign_item* it = &j->items[k];
  if (j->o->run) {
    j->o->run(k, it, j->o->user);
    return;
  }
  const double t0 = ht_monotonic_s();
  it->status = ht_study_run_scenario(it->yaml, j->o->params_path, j->o->sets, j->o->nsets,
                                     j->o->integrator, &it->metrics, it->err, sizeof it->err);
  it->have_metrics = it->status == HT_OK;
  it->wall_s = ht_monotonic_s() - t0;
}

static int campaign_emit(long k, void* ctx) {
  campaign_job* j = ctx;
  return j->o->progress ? j->o->progress(k, &j->items[k], j->o->user) : 0;
}

static int campaign_stop(void* ctx) {
  const campaign_job* j = ctx;
  return j->o->stop ? j->o->stop(j->o->user) : 0;
}

long ht_campaign_run(const ht_campaign_options* o, ht_campaign_item* items, int n) {
  campaign_job j = {.o = o, .items = items};
  ht_pool_ops ops = {.work = campaign_work, .emit = campaign_emit, .stop = campaign_stop};
  return ht_pool_run(n, o->jobs, &ops, &j);
}
