/* run_plot.c -- a run's figure with what its scenario knows (hydrotherm_run.h):
 * the title from its name and description, the windows from its schedules. */
#include <stdio.h>
#include <string.h>

#include "hydrotherm/hydrotherm_config.h"
#include "hydrotherm/hydrotherm_results.h"
#include "hydrotherm/hydrotherm_run.h"

int ht_run_plot_windows(const ht_config* c, ht_plot_window* out, int n) {
  ht_disturbance d[64];
  const int m = ht_config_disturbances(c, d, 64);
  const int k_max = m < 64 ? m : 64;
  int k = 0;
  for (; k < k_max && out && k < n; ++k) {
    out[k].t_on_s = d[k].t_on_s;
    out[k].t_off_s = d[k].t_off_s;
    ht_plot_window_label(out[k].label, sizeof out[k].label, d[k].input, d[k].value, d[k].base);
  }
  return k_max;
}

int ht_run_plot(const char* csv_path, const char* out_path, const ht_config* c,
                const char* params, char* err, size_t errlen) {
  ht_plot_window win[64];
  ht_plot_info info = {.params = params};
  char title[768];
  if (c) {
    const char* desc = ht_config_description(c);
    snprintf(title, sizeof title, "%s", ht_config_name(c));
    info.scenario = title;
    info.description = desc && desc[0] ? desc : NULL;
    const int m = ht_run_plot_windows(c, win, 64);
    info.windows = win;
    info.nwindows = m < 64 ? m : 64;
    info.have_windows = 1;
  }
  return ht_plot_run(csv_path, out_path, &info, err, errlen);
}
