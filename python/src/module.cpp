// module.cpp -- hydrotherm._hydrotherm: the C API of libhydrotherm for Python
// (pybind11).  A thin front-end, like cli/: it calls the public headers only.
// The Python package (python/hydrotherm/__init__.py) builds the user's API on
// top (Scenario recipes, DataFrames, process-pool sweeps).
//
// The GIL is released while the library runs (a world's run, a design, a
// calibration, the lag study, a bench loop) and taken again only where the
// library calls back into Python: a run's sample hook every kInterruptEvery
// samples (Ctrl-C: PyErr_CheckSignals) and a control law written in Python.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include "hydrotherm/hydrotherm.h"
#include "hydrotherm/hydrotherm_calib.h"
#include "hydrotherm/hydrotherm_control.h"
#include "hydrotherm/hydrotherm_linear.h"
#include "hydrotherm/hydrotherm_studies.h"
#include "hydrotherm/hydrotherm_run.h"

namespace py = pybind11;

namespace {

// ---------------------------------------------------------------- errors
// hydrotherm.Error: the library's one-line message; .code is the code's name.
struct ht_error : std::runtime_error {
  int code;
  ht_error(int c, const std::string& m) : std::runtime_error(m), code(c) {}
};

[[noreturn]] void fail(int code, const std::string& msg) {
  throw ht_error(code, msg.empty() ? std::string(ht_code_name(code)) : msg);
}

// A stop hook that asks Python whether a signal (Ctrl-C) arrived.  Called
// from library code that runs without the GIL; the pending exception stays
// set and is raised by the caller once the library returns.
struct interrupt_check {
  bool interrupted = false;
  PyObject *type = nullptr, *value = nullptr, *tb = nullptr;
  bool check() {
    if (interrupted) return true;
    py::gil_scoped_acquire g;
    if (PyErr_CheckSignals() != 0) {
      PyErr_Fetch(&type, &value, &tb);
      interrupted = true;
    }
    return interrupted;
  }
  // With the GIL: raise what was caught (KeyboardInterrupt).
  void reraise() {
    if (!interrupted) return;
    interrupted = false;
    PyErr_Restore(type, value, tb);
    type = value = tb = nullptr;
    throw py::error_already_set();
  }
  static int stop(void* user) { return static_cast<interrupt_check*>(user)->check() ? 1 : 0; }
};

constexpr long kInterruptEvery = 256; // samples between two looks for Ctrl-C

// ---------------------------------------------------------------- config
struct Config {
  ht_config* c = nullptr;
  Config() : c(ht_config_create()) {
    if (!c) throw std::bad_alloc();
  }
  explicit Config(ht_config* own) : c(own) {
    if (!c) throw std::bad_alloc();
  }
  Config(const Config&) = delete;
  ~Config() { ht_config_free(&c); }
  void load_yaml(const std::string& path) {
    char err[1024] = "";
    const int rc = ht_config_load_yaml(c, path.c_str(), err, sizeof err);
    if (rc != HT_OK) fail(rc, err);
  }
  void load_params(const std::string& path) {
    char err[1024] = "";
    const int rc = ht_config_load_params(c, path.c_str(), err, sizeof err);
    if (rc != HT_OK) fail(rc, err);
  }
  void set(const std::string& key, double v) {
    char err[512] = "";
    const int rc = ht_config_set(c, key.c_str(), v, err, sizeof err);
    if (rc != HT_OK) fail(rc, err);
  }
  void set_arg(const std::string& arg) {
    char err[512] = "";
    const int rc = ht_config_set_arg(c, arg.c_str(), err, sizeof err);
    if (rc != HT_OK) fail(rc, err);
  }
  double get(const std::string& key) const {
    double v = 0;
    const int rc = ht_config_get(c, key.c_str(), &v);
    if (rc != HT_OK) fail(rc, "no key '" + key + "'");
    return v;
  }
  std::string name() const {
    const char* n = ht_config_name(c);
    return n ? n : "";
  }
  std::string description() const { return ht_config_description(c); }
  // the scenario's disturbance windows for a figure (ht_run_plot_windows)
  py::list plot_windows() const {
    ht_plot_window w[64];
    const int n = ht_run_plot_windows(c, w, 64);
    py::list out;
    for (int k = 0; k < n && k < 64; ++k) out.append(py::make_tuple(w[k].t_on_s, w[k].t_off_s, std::string(w[k].label)));
    return out;
  }
  std::vector<std::pair<double, double>> schedule(const std::string& input) const {
    ht_step s[HT_MAX_STEPS];
    const int n = ht_config_schedule(c, input.c_str(), s, HT_MAX_STEPS);
    if (n < 0) fail(n, "no schedule '" + input + "'");
    std::vector<std::pair<double, double>> out;
    for (int i = 0; i < n && i < HT_MAX_STEPS; ++i) out.emplace_back(s[i].t_s, s[i].value);
    return out;
  }
  void add_step(const std::string& input, double t, double v) {
    const int rc = ht_config_add_step(c, input.c_str(), t, v);
    if (rc != HT_OK) fail(rc, "add_step '" + input + "': " + ht_code_name(rc));
  }
  std::unique_ptr<Config> clone() const { return std::make_unique<Config>(ht_config_clone(c)); }
};

// ---------------------------------------------------------------- sensors, actuators
py::dict actuators_dict(const ht_actuators& a) {
  py::dict d;
  d["u_fan_V"] = a.u_fan_V;
  d["u_pump_V"] = a.u_pump_V;
  d["duty_fan"] = a.duty_fan;
  d["duty_pump"] = a.duty_pump;
  d["Q_heater_W"] = a.Q_heater_W;
  d["poppet"] = py::make_tuple(a.poppet[0], a.poppet[1], a.poppet[2], a.poppet[3]);
  return d;
}

// ---------------------------------------------------------------- a law written in Python
// The object: period (s, > 0), step(t, sensors) -> actuators; optional
// state_size (int) with reset(x) and step(t, sensors, x) on the state the
// runner keeps (numpy view: copied with the world), optional reference(t).
// step returns an Actuators (taken whole), a dict of some of its fields (the
// others held) or None (all held).
struct PyLaw {
  py::object obj;
  std::string name;
  int nstate = 0;
  double period = 0.0;
  bool has_reference = false, has_reset = false;
  // the first Python exception a callback raised (raised again by the runner)
  PyObject *etype = nullptr, *evalue = nullptr, *etb = nullptr;
  ht_controller law{};

  void store_error() {
    if (!etype) PyErr_Fetch(&etype, &evalue, &etb);
    else PyErr_Clear();
  }
  void reraise() {
    if (!etype) return;
    PyErr_Restore(etype, evalue, etb);
    etype = evalue = etb = nullptr;
    throw py::error_already_set();
  }
  ~PyLaw() {
    py::gil_scoped_acquire g;
    obj = py::object();
    Py_XDECREF(etype);
    Py_XDECREF(evalue);
    Py_XDECREF(etb);
  }
};

py::array_t<double> state_view(double* x, int n) {
  // a view on the runner's state (no copy, no owner: valid during the call)
  return py::array_t<double>({(py::ssize_t)n}, {(py::ssize_t)sizeof(double)}, x, py::none());
}

int law_state_size(const void* content) { return static_cast<const PyLaw*>(content)->nstate; }

void law_reset(const void* content, double* x) {
  auto* L = const_cast<PyLaw*>(static_cast<const PyLaw*>(content));
  for (int i = 0; i < L->nstate; ++i) x[i] = 0.0;
  if (!L->has_reset || L->nstate == 0) return;
  py::gil_scoped_acquire g;
  try {
    L->obj.attr("reset")(state_view(x, L->nstate));
  } catch (py::error_already_set& e) {
    e.restore();
    L->store_error();
  }
}

void set_field(ht_actuators* a, const std::string& k, py::handle v) {
  if (k == "u_fan_V") a->u_fan_V = v.cast<double>();
  else if (k == "u_pump_V") a->u_pump_V = v.cast<double>();
  else if (k == "duty_fan") a->duty_fan = v.cast<double>();
  else if (k == "duty_pump") a->duty_pump = v.cast<double>();
  else if (k == "Q_heater_W") a->Q_heater_W = v.cast<double>();
  else if (k == "poppet") {
    auto p = v.cast<std::vector<int>>();
    if (p.size() != 4) throw py::value_error("poppet: expected 4 outputs (fan s1, s2, pump s1, s2)");
    for (int i = 0; i < 4; ++i) a->poppet[i] = p[i];
  } else
    throw py::key_error("unknown actuator '" + k +
                        "': expected u_fan_V, u_pump_V, duty_fan, duty_pump, Q_heater_W, poppet");
}

int law_step(const void* content, double* x, double t, const ht_sensors* s, ht_actuators* a) {
  auto* L = const_cast<PyLaw*>(static_cast<const PyLaw*>(content));
  py::gil_scoped_acquire g;
  if (L->etype) return -1;
  try {
    py::object r = L->nstate > 0 ? L->obj.attr("step")(t, *s, state_view(x, L->nstate))
                                 : L->obj.attr("step")(t, *s);
    if (r.is_none()) return 0;
    if (py::isinstance<ht_actuators>(r)) {
      *a = r.cast<ht_actuators>();
      return 0;
    }
    if (py::isinstance<py::dict>(r)) {
      for (auto kv : r.cast<py::dict>()) set_field(a, kv.first.cast<std::string>(), kv.second);
      return 0;
    }
    throw py::type_error("step must return an Actuators, a dict of actuator values or None");
  } catch (py::error_already_set& e) {
    e.restore();
    L->store_error();
  } catch (py::builtin_exception& e) {
    e.set_error();
    L->store_error();
  } catch (std::exception& e) {
    PyErr_SetString(PyExc_TypeError, e.what());
    L->store_error();
  }
  return -1;
}

double law_reference(const void* content, const double* x, double t) {
  (void)x;
  auto* L = const_cast<PyLaw*>(static_cast<const PyLaw*>(content));
  if (!L->has_reference) return NAN;
  py::gil_scoped_acquire g;
  try {
    return L->obj.attr("reference")(t).cast<double>();
  } catch (py::error_already_set& e) {
    e.restore();
    L->store_error();
  }
  return NAN;
}

double law_period(const void* content) { return static_cast<const PyLaw*>(content)->period; }

// by field: members the table gains later stay NULL (optional)
ht_controller_ops pylaw_ops() {
  ht_controller_ops o{};
  o.name = "python";
  o.state_size = law_state_size;
  o.reset = law_reset;
  o.step = law_step;
  o.reference = law_reference;
  o.period_s = law_period;
  return o;
}
const ht_controller_ops k_pylaw_ops = pylaw_ops();

std::shared_ptr<PyLaw> make_law(py::object obj) {
  auto L = std::make_shared<PyLaw>();
  L->obj = obj;
  L->name = py::str(py::type::of(obj).attr("__name__"));
  if (!py::hasattr(obj, "step")) throw py::type_error("a controller needs step(t, sensors)");
  if (!py::hasattr(obj, "period")) throw py::type_error("a controller needs a period (s)");
  L->period = obj.attr("period").cast<double>();
  if (!(L->period > 0) || !std::isfinite(L->period))
    throw py::value_error("controller period: expected a number of seconds > 0");
  if (py::hasattr(obj, "state_size")) L->nstate = obj.attr("state_size").cast<int>();
  if (L->nstate < 0) throw py::value_error("controller state_size: expected >= 0");
  L->has_reset = py::hasattr(obj, "reset");
  L->has_reference = py::hasattr(obj, "reference");
  L->law.content = L.get();
  L->law.ops = &k_pylaw_ops;
  return L;
}

// ---------------------------------------------------------------- world
struct World {
  ht_world* w = nullptr;
  std::shared_ptr<PyLaw> law; // a Python law the model runs (shared by copies)
  double duration_s = 0, period_s = 0;
  std::string name;
  World() = default;
  World(const World&) = delete;
  ~World() { ht_world_free(&w); }
  std::string errmsg() const { return w ? ht_world_errmsg(w) : ""; }
};

// The run options of a scenario (its keys rtol, atol_scale, reinit_du_V and
// the integrator), as every run of the library takes them.
ht_run_options options_of(const Config& cfg, const std::string& integrator) {
  ht_run_options o;
  char err[512] = "";
  const int rc = ht_run_options_of(cfg.c, integrator.empty() ? nullptr : integrator.c_str(), &o,
                                   err, sizeof err);
  if (rc != HT_OK) fail(rc, err);
  return o;
}

std::unique_ptr<World> world_build(const Config& cfg, py::object controller,
                                   const std::string& integrator, const Config* design) {
  auto W = std::make_unique<World>();
  W->w = ht_world_create();
  if (!W->w) throw std::bad_alloc();
  if (!controller.is_none()) W->law = make_law(controller);
  const ht_run_options o = options_of(cfg, integrator);
  W->name = cfg.name();
  ht_config_get(cfg.c, "duration_s", &W->duration_s);
  ht_config_get(cfg.c, "period_s", &W->period_s);
  if (W->law) W->period_s = W->law->period;
  interrupt_check ic;
  int rc;
  char err[1024] = "";
  {
    py::gil_scoped_release r;
    ht_design_options dopt{};
    dopt.stop = interrupt_check::stop;
    dopt.user = &ic;
    dopt.design = design ? design->c : nullptr; // designed apart: the law on `design`, the plant cfg's
    rc = ht_scenario_build(W->w, cfg.c, nullptr, &dopt, err, sizeof err);
    if (rc == HT_OK && W->law) {
      rc = ht_world_set_controller(W->w, &W->law->law);
      if (rc != HT_OK) snprintf(err, sizeof err, "%s", ht_world_errmsg(W->w));
    }
    if (rc == HT_OK) {
      rc = ht_world_init(W->w, &o);
      if (rc != HT_OK) snprintf(err, sizeof err, "initialization failed: %s", ht_world_errmsg(W->w));
    }
  }
  ic.reraise();
  if (W->law) W->law->reraise();
  if (rc != HT_OK) fail(rc, err[0] ? err : W->errmsg());
  return W;
}

std::vector<std::string> signal_names(const World& W) {
  std::vector<std::string> v;
  const int n = ht_world_signal_count(W.w);
  for (int i = 0; i < n; ++i) v.emplace_back(ht_world_signal_name(W.w, i));
  return v;
}
std::vector<std::string> signal_units(const World& W) {
  std::vector<std::string> v;
  const int n = ht_world_signal_count(W.w);
  for (int i = 0; i < n; ++i) v.emplace_back(ht_world_signal_unit(W.w, i));
  return v;
}

// ---- the run: the one place a run's rows are taken -----------------------------
// A run hands its rows to Python as one rows x columns array (the buffer is
// the array's: no copy) with the columns' names and units.
py::array_t<double> rows_array(std::vector<double>&& data, int ncol) {
  const py::ssize_t nrow = (py::ssize_t)(data.size() / (size_t)std::max(ncol, 1));
  auto* buf = new std::vector<double>(std::move(data));
  py::capsule owner(buf, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  return py::array_t<double>({nrow, (py::ssize_t)ncol},
                             {(py::ssize_t)(ncol * sizeof(double)), (py::ssize_t)sizeof(double)},
                             buf->data(), owner);
}

// The rows expected, reserved up to 256 MB (a longer run grows its buffer).
void reserve_rows(std::vector<double>& v, double t0, double t_end, double period_s, long every,
                  int ncol) {
  if (period_s > 0 && t_end > t0)
    v.reserve((size_t)std::fmin(((t_end - t0) / period_s / (double)every + 3.0) * ncol, 32e6));
}

// The library's run (hydrotherm_run.h) into a sink of ours: the columns of
// every results file (ht_run_columns_of), every `every`-th sample and the end
// state; the stop hook looks for Ctrl-C every kInterruptEvery samples.
struct frame_sink {
  std::vector<double> data;
  std::vector<std::string> names, units;
  int ncol = 0;
  double t0 = 0;
  long count = 0;
  interrupt_check ic;
};

int frame_begin(void* content, const ht_run_columns* c, char* err, size_t errlen) {
  (void)err, (void)errlen;
  auto* F = static_cast<frame_sink*>(content);
  F->ncol = c->ncol;
  F->names.assign(c->names, c->names + c->ncol);
  F->units.assign(c->units, c->units + c->ncol);
  reserve_rows(F->data, F->t0, c->duration_s, c->period_s, c->every > 0 ? c->every : 1, c->ncol);
  return HT_OK;
}

int frame_row(void* content, const double* v, char* err, size_t errlen) {
  (void)err, (void)errlen;
  auto* F = static_cast<frame_sink*>(content);
  F->data.insert(F->data.end(), v, v + F->ncol);
  return HT_OK;
}

ht_sink_ops frame_ops() {
  ht_sink_ops o{};
  o.begin = frame_begin;
  o.row = frame_row;
  return o;
}
const ht_sink_ops k_frame_ops = frame_ops();

int frame_stop(void* user) {
  auto* F = static_cast<frame_sink*>(user);
  return ++F->count % kInterruptEvery == 0 && F->ic.check() ? 1 : 0;
}

// The outputs' header from what the Python recipe names (Scenario._meta_inputs):
// None, or (kind, scenario file, overlay, [sets], design overlay, [design sets]),
// each file None or a path; ht_run_meta_inputs and ht_run_meta_design.
std::optional<ht_run_meta> meta_inputs(py::object in) {
  if (in.is_none()) return std::nullopt;
  auto t = in.cast<py::tuple>();
  if (t.size() != 6) throw py::value_error("meta: expected 6 fields");
  auto str = [](py::handle h) { return h.is_none() ? std::string() : h.cast<std::string>(); };
  const std::string kind = str(t[0]), yaml = str(t[1]), params = str(t[2]), dparams = str(t[4]);
  const auto sets = t[3].cast<std::vector<std::string>>();
  const auto dsets = t[5].cast<std::vector<std::string>>();
  std::vector<const char*> sv, dv;
  for (const auto& x : sets) sv.push_back(x.c_str());
  for (const auto& x : dsets) dv.push_back(x.c_str());
  ht_run_meta m;
  char err[1024] = "";
  int rc = ht_run_meta_inputs(&m, kind.empty() ? nullptr : kind.c_str(),
                              yaml.empty() ? nullptr : yaml.c_str(),
                              params.empty() ? nullptr : params.c_str(), sv.data(), int(sv.size()),
                              err, sizeof err);
  if (rc == HT_OK)
    rc = ht_run_meta_design(&m, dparams.empty() ? nullptr : dparams.c_str(), dv.data(),
                            int(dv.size()), err, sizeof err);
  if (rc != HT_OK) fail(rc, err);
  return m;
}

// The '#' lines of a run's meta (ht_run_meta_format, as a results CSV begins).
std::string meta_text(const ht_run_meta& m) {
  std::string s(size_t(ht_run_meta_format(&m, nullptr, 0)) + 1, '\0');
  s.resize(size_t(ht_run_meta_format(&m, s.data(), s.size())));
  return s;
}

// Runs into the frame sink: the world W (ht_run_world) or, W NULL, the
// scenario cfg (ht_run_config: the world, its law and its run options are the
// library's).  The rows as (array, names, units, run result).
py::tuple run_to_frame(World* W, const Config* cfg, const Config* design, double t_end, long every,
                       const std::string& integrator, py::object meta_in) {
  const std::optional<ht_run_meta> meta = meta_inputs(meta_in);
  if (every < 1) throw py::value_error("every: expected an integer >= 1");
  frame_sink F;
  F.t0 = W ? ht_world_time(W->w) : 0.0;
  ht_sink* sink = ht_sink_create(&k_frame_ops, &F, every, 1);
  if (!sink) throw std::bad_alloc();
  ht_run_spec spec = {};
  spec.every = every;
  spec.stop = frame_stop;
  spec.user = &F;
  spec.integrator = integrator.empty() ? nullptr : integrator.c_str();
  spec.design = design ? design->c : nullptr; // the law designed apart (ht_run_spec.design)
  spec.meta = meta ? &*meta : nullptr;
  ht_run_result r;
  {
    py::gil_scoped_release g;
    if (W) {
      spec.name = W->name.c_str();
      ht_run_world(W->w, t_end, W->period_s, &spec, &sink, 1, &r);
    } else {
      ht_run_config(cfg->c, &spec, &sink, 1, &r);
    }
  }
  ht_sink_free(&sink);
  F.ic.reraise();
  if (W && W->law) W->law->reraise();
  if (r.status != HT_OK) fail(r.status, r.err);
  py::dict res;
  res["t_end_s"] = r.t_end_s;
  res["samples"] = r.samples;
  res["wall_s"] = r.wall_s;
  res["header"] = meta_text(r.meta);
  if (r.have_metrics) {
    py::dict m;
    m["ess_K"] = r.metrics.ess_K, m["emax_K"] = r.metrics.emax_K, m["pavg_W"] = r.metrics.pavg_W;
    m["t_reach_s"] = r.metrics.t_reach_s, m["E_in_J"] = r.metrics.E_in_J;
    m["E_air_J"] = r.metrics.E_air_J, m["E_out_J"] = r.metrics.E_out_J;
    m["E_stored_J"] = r.metrics.E_stored_J, m["reversed"] = r.metrics.reversed;
    m["steps"] = r.stats.steps, m["rhs_evals"] = r.stats.rhs_evals;
    m["jac_evals"] = r.stats.jac_evals, m["err_test_fails"] = r.stats.err_test_fails;
    m["nonlin_fails"] = r.stats.nonlin_fails, m["events"] = r.stats.events;
    m["reinits"] = r.stats.reinits;
    res["metrics"] = m;
  }
  const int ncol = F.ncol;
  return py::make_tuple(rows_array(std::move(F.data), ncol), F.names, F.units, res);
}

py::tuple world_run(World& W, double t_end, long every, py::object meta) {
  py::tuple t = run_to_frame(&W, nullptr, nullptr, t_end, every, "", meta);
  return py::make_tuple(t[0], t[1], t[2], t[3]);
}

py::tuple config_run(const Config& cfg, long every, const std::string& integrator, const Config* design,
                     py::object meta) {
  return run_to_frame(nullptr, &cfg, design, 0.0, every, integrator, meta);
}

std::unique_ptr<World> world_copy(const World& W) {
  auto C = std::make_unique<World>();
  C->law = W.law;
  C->duration_s = W.duration_s;
  C->period_s = W.period_s;
  C->name = W.name;
  int rc;
  {
    py::gil_scoped_release r;
    C->w = ht_world_create_like(W.w);
    rc = C->w ? ht_world_copy(C->w, W.w) : HT_ENOMEM;
  }
  if (W.law) W.law->reraise();
  if (rc != HT_OK) fail(rc, C->w ? C->errmsg() : "out of memory");
  return C;
}

py::dict world_metrics(const World& W) {
  ht_metrics m;
  const int rc = ht_world_get_metrics(W.w, &m);
  if (rc != HT_OK) fail(rc, W.errmsg());
  py::dict d;
#define HT_PY_METRIC(name, unit, doc) d[#name] = m.name;
  HT_RUN_METRICS(HT_PY_METRIC)
#undef HT_PY_METRIC
  d["reversed"] = m.reversed;
  return d;
}

py::dict world_stats(const World& W) {
  ht_stats s;
  const int rc = ht_world_get_stats(W.w, &s);
  if (rc != HT_OK) fail(rc, W.errmsg());
  py::dict d;
  d["steps"] = s.steps;
  d["rhs_evals"] = s.rhs_evals;
  d["jac_evals"] = s.jac_evals;
  d["err_test_fails"] = s.err_test_fails;
  d["nonlin_fails"] = s.nonlin_fails;
  d["events"] = s.events;
  d["reinits"] = s.reinits;
  return d;
}

double world_signal(const World& W, const std::string& name) {
  double v;
  const int rc = ht_world_get(W.w, name.c_str(), &v);
  if (rc != HT_OK) fail(rc, "no signal '" + name + "'");
  return v;
}

double world_run_to_rest(World& W, double t_max) {
  interrupt_check ic;
  double t = 0;
  int rc;
  {
    py::gil_scoped_release r;
    rc = ht_world_run_to_rest_stop(W.w, t_max, interrupt_check::stop, &ic, &t);
  }
  ic.reraise();
  if (W.law) W.law->reraise();
  if (rc != HT_OK) {
    const std::string why = W.errmsg();
    fail(rc, "the plant did not come to rest within " + std::to_string(t_max) + " s" +
                 (why.empty() ? "" : ": " + why));
  }
  return t;
}

// ---- linear model ----------------------------------------------------------------
py::array_t<double> matrix(const double* a, int r, int c) {
  py::array_t<double> m({r, c});
  if (r > 0 && c > 0) std::memcpy(m.mutable_data(), a, sizeof(double) * (size_t)r * (size_t)c);
  return m;
}
py::array_t<double> vec(const double* a, int n) { return matrix(a, 1, n).attr("reshape")(n); }

py::dict world_linearize(World& W, std::vector<std::string> inputs, std::vector<std::string> outputs) {
  std::vector<const char*> in, out;
  for (auto& s : inputs) in.push_back(s.c_str());
  for (auto& s : outputs) out.push_back(s.c_str());
  ht_linear L;
  std::memset(&L, 0, sizeof L);
  char err[1024] = "";
  int rc;
  {
    py::gil_scoped_release r;
    rc = ht_linearize(W.w, in.empty() ? nullptr : in.data(), (int)in.size(),
                      out.empty() ? nullptr : out.data(), (int)out.size(), &L, err, sizeof err);
  }
  if (W.law) W.law->reraise();
  if (rc != HT_OK) fail(rc, err[0] ? err : W.errmsg());
  py::dict d;
  d["A"] = matrix(L.A, L.nx, L.nx);
  d["B"] = matrix(L.B, L.nx, L.nu);
  d["C"] = matrix(L.C, L.ny, L.nx);
  d["D"] = matrix(L.D, L.ny, L.nu);
  std::vector<std::string> st, stu, inn, inu, on, ou, eigs;
  for (int i = 0; i < L.nx; ++i) st.emplace_back(L.states[i]), stu.emplace_back(L.state_units[i]);
  for (int i = 0; i < L.nu; ++i) inn.emplace_back(L.inputs[i]), inu.emplace_back(L.input_units[i]);
  for (int i = 0; i < L.ny; ++i) on.emplace_back(L.outputs[i]), ou.emplace_back(L.output_units[i]);
  for (int i = 0; i < L.nx; ++i) eigs.emplace_back(L.states[L.eig_state[i]]);
  d["states"] = st;
  d["state_units"] = stu;
  d["inputs"] = inn;
  d["input_units"] = inu;
  d["outputs"] = on;
  d["output_units"] = ou;
  d["x0"] = vec(L.x0, L.nx);
  d["u0"] = vec(L.u0, L.nu);
  d["y0"] = vec(L.y0, L.ny);
  d["xdot0"] = vec(L.xdot0, L.nx);
  d["eig_re"] = vec(L.eig_re, L.nx);
  d["eig_im"] = vec(L.eig_im, L.nx);
  d["eig_state"] = eigs;
  d["t_s"] = L.t_s;
  d["dropped"] = L.dropped;
  ht_linear_free(&L);
  return d;
}

// ---------------------------------------------------------------- keys
py::list keys() {
  py::list l;
  const int n = ht_key_count();
  for (int i = 0; i < n; ++i) {
    const ht_key_info* k = ht_key_at(i);
    py::dict d;
    d["name"] = k->name;
    d["unit"] = k->unit;
    d["default"] = k->def;
    d["min"] = k->min;
    d["max"] = k->max;
    d["source"] = k->source ? k->source : "";
    d["doc"] = k->doc ? k->doc : "";
    l.append(d);
  }
  return l;
}

// ---------------------------------------------------------------- lag study
using opt_double = std::optional<double>;
// the library's defaults (ht_lag_options_default), then the values given
ht_lag_options lag_options(bool pump, opt_double offset, opt_double amp, opt_double freq,
                           opt_double t_max, const Config* base) {
  ht_lag_options o;
  ht_lag_options_default(&o);
  o.pump = pump ? 1 : 0;
  if (offset) o.offset_V = *offset;
  if (amp) o.amp_V = *amp;
  if (freq) o.freq_Hz = *freq;
  if (t_max) o.t_max_s = *t_max;
  o.base = base ? base->c : nullptr;
  return o;
}

py::dict lag_defaults() {
  ht_lag_options o;
  ht_lag_options_default(&o);
  py::dict d;
  d["offset_V"] = o.offset_V;
  d["amp_V"] = o.amp_V;
  d["freq_Hz"] = o.freq_Hz;
  d["t_max_s"] = o.t_max_s;
  return d;
}

py::dict lag_dict(const ht_lag_result& r) {
  py::dict d;
  d["lag_s"] = r.lag_s;
  d["phase_deg"] = r.phase_deg;
  d["amplitude_rpm"] = r.amplitude_rpm;
  d["mean_rpm"] = r.mean_rpm;
  d["t_end_s"] = r.t_end_s;
  d["periods"] = r.periods;
  d["converged"] = (bool)r.converged;
  return d;
}

py::dict lag_run(bool pump, opt_double offset, opt_double amp, opt_double freq, opt_double t_max,
                 const Config* base) {
  ht_lag_options o = lag_options(pump, offset, amp, freq, t_max, base);
  interrupt_check ic;
  o.stop = interrupt_check::stop;
  o.user = &ic;
  ht_lag_result r;
  char err[512] = "";
  int rc;
  {
    py::gil_scoped_release g;
    rc = ht_lag_run(&o, &r, err, sizeof err);
  }
  ic.reraise();
  if (rc != HT_OK) fail(rc, err);
  return lag_dict(r);
}

py::list lag_sweep(bool pump, const std::string& what, std::vector<double> values, opt_double offset,
                   opt_double amp, opt_double freq, opt_double t_max, const Config* base, int jobs) {
  ht_lag_sweep_options s{};
  s.lag = lag_options(pump, offset, amp, freq, t_max, base);
  if (what == "J") s.what = HT_LAG_SWEEP_J;
  else if (what == "f") s.what = HT_LAG_SWEEP_FREQ;
  else throw py::value_error("what: expected 'J' or 'f'");
  char err[512] = "";
  if (values.empty()) {
    double v[HT_LAG_MAX_SWEEP];
    const int n = ht_lag_sweep_defaults(&s.lag, s.what, v, HT_LAG_MAX_SWEEP, err, sizeof err);
    if (n < 0) fail(n, err);
    values.assign(v, v + n);
  }
  s.values = values.data();
  s.nvalues = (int)values.size();
  s.jobs = jobs;
  std::vector<ht_lag_point> pts(values.size());
  int n;
  {
    py::gil_scoped_release g;
    n = ht_lag_sweep(&s, pts.data());
  }
  if (n < 0) fail(n, "lag sweep: out of memory");
  py::list l;
  for (int i = 0; i < n; ++i) {
    py::dict d = lag_dict(pts[i].r);
    d["value"] = pts[i].value;
    d["status"] = ht_code_name(pts[i].status);
    d["error"] = pts[i].err;
    l.append(d);
  }
  return l;
}

// ---------------------------------------------------------------- calibration
std::string read_tmp(FILE* f) {
  std::string s;
  std::rewind(f);
  char buf[65536];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) s.append(buf, n);
  std::fclose(f);
  return s;
}

struct Calib {
  ht_calib* c = nullptr;
  explicit Calib(const std::string& path) {
    char err[1024] = "";
    const int rc = ht_calib_load(path.c_str(), &c, err, sizeof err);
    if (rc != HT_OK) fail(rc, err);
  }
  Calib(const Calib&) = delete;
  ~Calib() { ht_calib_free(&c); }
  void fit(int jobs, int max_iter, py::object progress) {
    ht_calib_options o;
    ht_calib_options_default(&o);
    if (jobs > 0) o.jobs = jobs;
    if (max_iter > 0) o.max_iter = max_iter;
    interrupt_check ic;
    struct ctx {
      interrupt_check* ic;
      py::object progress;
      PyObject *t = nullptr, *v = nullptr, *tb = nullptr;
    } x{&ic, progress};
    o.user = &x;
    o.stop = [](void* u) { return static_cast<ctx*>(u)->ic->check() ? 1 : 0; };
    if (!progress.is_none())
      o.progress = [](const ht_calib*, int it, double cost, void* u) {
        auto* X = static_cast<ctx*>(u);
        py::gil_scoped_acquire g;
        if (X->t) return;
        try {
          X->progress(it, cost);
        } catch (py::error_already_set& e) {
          e.restore();
          PyErr_Fetch(&X->t, &X->v, &X->tb);
        }
      };
    int rc;
    {
      py::gil_scoped_release g;
      rc = ht_calib_fit(c, &o);
    }
    ic.reraise();
    if (x.t) {
      PyErr_Restore(x.t, x.v, x.tb);
      throw py::error_already_set();
    }
    if (rc != HT_OK) fail(rc, ht_calib_errmsg(c));
  }
  std::string status() const { return ht_calib_status(c); }
  py::list params() const {
    py::list l;
    for (int i = 0; i < ht_calib_param_count(c); ++i) {
      ht_calib_param p;
      ht_calib_param_get(c, i, &p);
      py::dict d;
      d["name"] = ht_calib_param_name(c, i);
      d["lo"] = p.lo, d["hi"] = p.hi, d["log_scale"] = (bool)p.log_scale;
      d["initial"] = p.initial, d["value"] = p.value, d["stderr"] = p.stderr_;
      l.append(d);
    }
    return l;
  }
  py::list residuals() const {
    py::list l;
    for (int i = 0; i < ht_calib_residual_count(c); ++i) {
      ht_calib_residual r;
      ht_calib_residual_get(c, i, &r);
      py::dict d;
      d["name"] = r.name;
      d["target"] = r.target, d["sigma"] = r.sigma, d["initial"] = r.initial, d["final"] = r.final_;
      l.append(d);
    }
    return l;
  }
  py::dict summary() const {
    ht_calib_summary s;
    ht_calib_get_summary(c, &s);
    py::dict d;
    d["cost_initial"] = s.cost_initial, d["cost_final"] = s.cost_final;
    d["chi2_reduced"] = s.chi2_reduced, d["iterations"] = s.iterations;
    d["evaluations"] = s.evaluations, d["runs"] = s.runs, d["wall_s"] = s.wall_s;
    return d;
  }
  std::string text(int (*fn)(const ht_calib*, FILE*)) const {
    FILE* f = std::tmpfile();
    if (!f) fail(HT_EFILE, "cannot create a temporary file");
    fn(c, f);
    return read_tmp(f);
  }
  std::vector<std::string> series_names() const {
    std::vector<std::string> v;
    for (int k = 0; k < ht_calib_series_count(c); ++k) v.emplace_back(ht_calib_series_name(c, k));
    return v;
  }
  std::string series_csv(int k) const {
    if (k < 0 || k >= ht_calib_series_count(c)) throw py::index_error("no such series");
    FILE* f = std::tmpfile();
    if (!f) fail(HT_EFILE, "cannot create a temporary file");
    ht_calib_write_series(c, k, f);
    return read_tmp(f);
  }
};

// ---------------------------------------------------------------- bench
struct VirtualBench {
  std::unique_ptr<Config> cfg;
  std::string host;
  ht_vbench_options o;
  volatile sig_atomic_t stop_flag = 0;
  std::thread th;
  int rc = HT_OK;
  char err[512] = "";
  VirtualBench(const Config& c, int port, bool lockstep, double t_end) : cfg(c.clone()), host("127.0.0.1") {
    ht_vbench_options_default(&o);
    o.host = host.c_str();
    o.port = port;
    o.lockstep = lockstep ? 1 : 0;
    o.t_end_s = t_end;
    o.stop = &stop_flag;
    th = std::thread([this] { rc = ht_virtual_bench_run(cfg->c, &o, err, sizeof err); });
  }
  void stop() {
    if (!th.joinable()) return;
    stop_flag = 1;
    {
      py::gil_scoped_release g;
      th.join();
    }
    if (rc != HT_OK) fail(rc, err);
  }
  bool running() const { return th.joinable(); }
  ~VirtualBench() {
    if (th.joinable()) {
      stop_flag = 1;
      th.join();
    }
  }
};

py::dict bench_run(const Config& cfg, const std::string& uri, py::object controller, double duration,
                   bool lockstep, py::object meta_in, const std::string& params_text) {
  const std::optional<ht_run_meta> meta = meta_inputs(meta_in);
  std::shared_ptr<PyLaw> law;
  if (!controller.is_none()) law = make_law(controller);
  ht_io io;
  char err[1024] = "";
  int rc = ht_io_open(uri.c_str(), nullptr, &io, err, sizeof err);
  if (rc != HT_OK) fail(rc, err);
  ht_bench_options o;
  ht_bench_options_default(&o);
  o.duration_s = duration;
  o.lockstep = lockstep ? 1 : 0;
  o.controller = law ? &law->law : nullptr;
  o.io_uri = uri.c_str();
  o.meta = meta ? &*meta : nullptr; // the log's header: the recipe's files and sets
  if (meta && meta->scenario_path[0]) o.scenario = meta->scenario_path;
  if (!params_text.empty()) o.params = params_text.c_str();
  FILE* log = std::tmpfile();
  o.log = log;
  volatile sig_atomic_t stop = 0;
  o.stop = &stop;
  ht_bench_result r;
  // The loop runs on a thread of its own: this (the main) thread looks for
  // Ctrl-C every 50 ms and raises the loop's stop flag (the loop then writes
  // the safe state and ends as stopped); the bench loop's stop is a flag.
  interrupt_check ic;
  {
    py::gil_scoped_release g;
    std::atomic<bool> finished{false};
    std::thread th([&] {
      rc = ht_bench_run(cfg.c, &io, &o, &r, err, sizeof err);
      finished = true;
    });
    while (!finished) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      if (!finished && !stop && ic.check()) stop = 1;
    }
    th.join();
    ht_io_close(&io);
  }
  std::string text = log ? read_tmp(log) : "";
  ic.reraise();
  if (law) law->reraise();
  if (rc != HT_OK) fail(rc, err);
  static const char* ends[] = {"done", "stopped", "fault", "lost"};
  py::dict d;
  d["end"] = ends[r.end];
  d["periods"] = r.periods;
  d["overruns"] = r.overruns;
  d["fault"] = r.fault;
  d["t_fault_s"] = r.t_fault_s;
  d["jitter_p50_s"] = r.jitter_p50_s;
  d["jitter_p99_s"] = r.jitter_p99_s;
  d["log"] = text;
  return d;
}

// Cost of one call of a Python law through the C ops table (the law's step
// with the GIL taken), measured over n calls on fixed sensors.
py::dict law_cost(py::object controller, long n) {
  auto L = make_law(controller);
  std::vector<double> x((size_t)std::max(L->nstate, 1));
  ht_sensors s;
  std::memset(&s, 0, sizeof s);
  s.T_engine_K = 320.0;
  s.T_radiator_K = 310.0;
  s.T_ambient_K = 300.0;
  ht_actuators a;
  std::memset(&a, 0, sizeof a);
  L->law.ops->reset(L->law.content, x.data());
  double t0, t1;
  int rc = 0;
  {
    py::gil_scoped_release g;
    t0 = ht_monotonic_s();
    for (long i = 0; i < n && rc == 0; ++i) {
      s.t_s = (double)i * L->period;
      rc = ht_controller_sample(&L->law, x.data(), s.t_s, &s, 10.0, &a);
    }
    t1 = ht_monotonic_s();
  }
  L->reraise();
  py::dict d;
  d["calls"] = n;
  d["seconds"] = t1 - t0;
  d["per_call_s"] = n > 0 ? (t1 - t0) / (double)n : 0.0;
  return d;
}

} // namespace

// ---------------------------------------------------------------- figures
// The panel table of a run's figure (ht_plot_panel_at): the one list the
// gnuplot figure and hydrotherm.plot both draw.
py::list plot_panels() {
  py::list out;
  auto s = [](const char* x) { return x ? py::object(py::str(x)) : py::object(py::none()); };
  for (int i = 0; i < ht_plot_panel_count(); ++i) {
    const ht_plot_panel* p = ht_plot_panel_at(i);
    py::list traces;
    for (int k = 0; k < p->ntraces; ++k) {
      const ht_plot_trace& t = p->traces[k];
      static const char* const kinds[] = {"line", "fill", "ess", "mean"};
      py::dict d;
      d["kind"] = kinds[t.kind];
      d["column"] = s(t.column);
      d["column_a"] = s(t.column_a);
      d["column_b"] = s(t.column_b);
      d["label"] = s(t.label);
      d["color"] = s(t.color);
      d["width"] = t.width;
      d["dashed"] = bool(t.dashed);
      d["right"] = bool(t.right);
      d["alt"] = bool(t.alt);
      d["scale"] = t.scale != 0.0 ? t.scale : 1.0;
      traces.append(d);
    }
    py::dict d;
    d["title"] = s(p->title);
    d["ylabel"] = s(p->ylabel);
    d["ylabel_alt"] = s(p->ylabel_alt);
    d["y2label"] = s(p->y2label);
    d["y2_celsius"] = bool(p->y2_celsius);
    d["y_from_zero"] = bool(p->y_from_zero);
    d["y_error"] = bool(p->y_error);
    d["traces"] = traces;
    out.append(d);
  }
  return out;
}

using darray = py::array_t<double, py::array::c_style | py::array::forcecast>;

// The windows of a logged input column (ht_plot_windows_of).
py::list plot_windows_of(const std::string& input, darray t, darray v) {
  if (t.size() != v.size()) throw std::invalid_argument("plot_windows_of: t and v differ in length");
  const int n = ht_plot_windows_of(input.c_str(), t.data(), v.data(), (long)t.size(), nullptr, 0);
  std::vector<ht_plot_window> w((size_t)(n > 0 ? n : 1));
  ht_plot_windows_of(input.c_str(), t.data(), v.data(), (long)t.size(), w.data(), n);
  py::list out;
  for (int k = 0; k < n; ++k) out.append(py::make_tuple(w[k].t_on_s, w[k].t_off_s, std::string(w[k].label)));
  return out;
}

// e_ss and e_max of a tracking error (ht_plot_error_stats).
py::tuple plot_error_stats(darray t, darray e) {
  if (t.size() != e.size()) throw std::invalid_argument("plot_error_stats: t and e differ in length");
  double ess, emax;
  ht_plot_error_stats(t.data(), e.data(), (long)t.size(), &ess, &emax);
  return py::make_tuple(ess, emax);
}

PYBIND11_MODULE(_hydrotherm, m) {
  m.doc() = "hydrotherm's C library (libhydrotherm) for Python: see the package hydrotherm";
  // hydrotherm.Error(message) with .code, the library's code name (HT_EINVAL, ...)
  m.attr("Error") = py::reinterpret_steal<py::object>(
      PyErr_NewExceptionWithDoc("hydrotherm._hydrotherm.Error",
                                "a failure of the library: its one-line message; .code names "
                                "the return code (HT_EINVAL, HT_EPARSE, HT_ESOLVER, ...)",
                                PyExc_RuntimeError, nullptr));
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ht_error& e) {
      py::object cls = py::module_::import("hydrotherm._hydrotherm").attr("Error");
      py::object err = cls(e.what());
      err.attr("code") = ht_code_name(e.code);
      PyErr_SetObject(cls.ptr(), err.ptr());
    }
  });
  m.attr("version") = ht_version();

  py::class_<Config>(m, "Config", "a scenario's configuration (ht_config): defaults, YAML, overlays, keys")
      .def(py::init<>())
      .def("load_yaml", &Config::load_yaml)
      .def("load_params", &Config::load_params)
      .def("set", &Config::set)
      .def("set_arg", &Config::set_arg)
      .def("get", &Config::get)
      .def("name", &Config::name)
      .def("description", &Config::description)
      .def("plot_windows", &Config::plot_windows)
      .def("schedule", &Config::schedule)
      .def("add_step", &Config::add_step)
      .def("clone", &Config::clone);

  py::class_<ht_sensors> sensors(m, "Sensors", "what the controller reads (HT_SENSOR_LIST)");
  sensors.def(py::init([]() {
    ht_sensors s;
    std::memset(&s, 0, sizeof s);
    return s;
  }));
#define HT_PY_SENSOR(field, id, unit, doc) sensors.def_readwrite(#field, &ht_sensors::field, doc " [" unit "]");
  HT_SENSOR_LIST(HT_PY_SENSOR)
#undef HT_PY_SENSOR
  sensors.def("__repr__", [](const ht_sensors& s) {
    char b[256];
    snprintf(b, sizeof b, "Sensors(t_s=%g, T_engine_K=%g, fan_rpm=%g, pump_rpm=%g)", s.t_s,
             s.T_engine_K, s.fan_rpm, s.pump_rpm);
    return std::string(b);
  });
  // the run's metrics and counts, the one list (HT_RUN_METRICS, hydrotherm_run.h)
  m.attr("metric_table") = [] {
    py::list l;
#define HT_PY_METRIC(name, unit, doc) l.append(py::make_tuple(#name, unit, doc));
    HT_RUN_METRICS(HT_PY_METRIC)
    HT_RUN_COUNTS(HT_PY_METRIC)
#undef HT_PY_METRIC
    return l;
  }();
  m.attr("sensor_units") = [] {
    py::dict d;
#define HT_PY_SENSOR_UNIT(field, id, unit, doc) d[#field] = unit;
    HT_SENSOR_LIST(HT_PY_SENSOR_UNIT)
#undef HT_PY_SENSOR_UNIT
    return d;
  }();

  py::class_<ht_actuators>(m, "Actuators", "what the controller writes (clamped by the runner)")
      .def(py::init([](double u_fan_V, double u_pump_V, double Q_heater_W, double duty_fan,
                       double duty_pump) {
             ht_actuators a;
             std::memset(&a, 0, sizeof a);
             a.u_fan_V = u_fan_V, a.u_pump_V = u_pump_V, a.Q_heater_W = Q_heater_W;
             a.duty_fan = duty_fan, a.duty_pump = duty_pump;
             return a;
           }),
           py::arg("u_fan_V") = 0.0, py::arg("u_pump_V") = 0.0, py::arg("Q_heater_W") = 0.0,
           py::arg("duty_fan") = 0.0, py::arg("duty_pump") = 0.0)
      .def_readwrite("u_fan_V", &ht_actuators::u_fan_V)
      .def_readwrite("u_pump_V", &ht_actuators::u_pump_V)
      .def_readwrite("Q_heater_W", &ht_actuators::Q_heater_W)
      .def_readwrite("duty_fan", &ht_actuators::duty_fan)
      .def_readwrite("duty_pump", &ht_actuators::duty_pump)
      .def("as_dict", &actuators_dict);

  py::class_<World>(m, "World", "a scenario's world (ht_scenario_build + ht_world_init)")
      .def(py::init(&world_build), py::arg("config"), py::arg("controller") = py::none(),
           py::arg("integrator") = "", py::arg("design") = nullptr)
      .def("run", &world_run, py::arg("t_end"), py::arg("every") = 1, py::arg("meta") = py::none(),
           "runs to t_end: (rows x signals array, names, units, result)")
      .def("copy", &world_copy)
      .def("metrics", &world_metrics)
      .def("stats", &world_stats)
      .def("signal", &world_signal)
      .def("signal_names", &signal_names)
      .def("signal_units", &signal_units)
      .def("run_to_rest", &world_run_to_rest, py::arg("t_max") = 3000.0)
      .def("linearize", &world_linearize, py::arg("inputs") = std::vector<std::string>{},
           py::arg("outputs") = std::vector<std::string>{})
      .def_property_readonly("time", [](const World& W) { return ht_world_time(W.w); })
      .def_readonly("duration_s", &World::duration_s)
      .def_readonly("period_s", &World::period_s)
      .def_readonly("name", &World::name);

  m.def("run_config", &config_run, py::arg("config"), py::arg("every") = 1,
        py::arg("integrator") = "", py::arg("design") = nullptr, py::arg("meta") = py::none(),
        "runs a scenario as `hydrotherm run` does: (rows x columns array, names, units, result)");
  m.def("keys", &keys);
  m.def("plot_panels", &plot_panels);
  {
    py::list inputs;
    for (int i = 0; ht_plot_window_input(i); ++i) inputs.append(ht_plot_window_input(i));
    m.attr("plot_window_inputs") = inputs;
    py::dict r;
    r["from_zero_top"] = HT_PLOT_FROM_ZERO_TOP;
    r["strip_above"] = HT_PLOT_STRIP_ABOVE;
    r["strip_below"] = HT_PLOT_STRIP_BELOW;
    m.attr("plot_ranges") = r;
  }
  m.def("plot_windows_of", &plot_windows_of, py::arg("input"), py::arg("t"), py::arg("v"));
  m.def("plot_error_stats", &plot_error_stats, py::arg("t"), py::arg("e"));
  m.def("lag_defaults", &lag_defaults, "the lag study's defaults (ht_lag_options_default)");
  m.def("lag_run", &lag_run, py::arg("pump"), py::arg("offset_V") = py::none(),
        py::arg("amp_V") = py::none(), py::arg("freq_Hz") = py::none(),
        py::arg("t_max_s") = py::none(), py::arg("base") = nullptr);
  m.def("lag_sweep", &lag_sweep, py::arg("pump"), py::arg("what"), py::arg("values"),
        py::arg("offset_V") = py::none(), py::arg("amp_V") = py::none(),
        py::arg("freq_Hz") = py::none(), py::arg("t_max_s") = py::none(),
        py::arg("base") = nullptr, py::arg("jobs") = 1);
  m.def("default_jobs", &ht_default_jobs);

  py::class_<Calib>(m, "Calib", "a targets file (ht_calib) and its fit")
      .def(py::init<const std::string&>())
      .def("fit", &Calib::fit, py::arg("jobs") = 0, py::arg("max_iter") = 0,
           py::arg("progress") = py::none())
      .def("status", &Calib::status)
      .def("params", &Calib::params)
      .def("residuals", &Calib::residuals)
      .def("summary", &Calib::summary)
      .def("report", [](const Calib& c) { return c.text(ht_calib_write_report); })
      .def("overlay", [](const Calib& c) { return c.text(ht_calib_write_overlay); })
      .def("series_names", &Calib::series_names)
      .def("series_csv", &Calib::series_csv);

  py::class_<VirtualBench>(m, "VirtualBench", "a virtual bench served from a thread")
      .def(py::init<const Config&, int, bool, double>(), py::arg("config"), py::arg("port"),
           py::arg("lockstep") = true, py::arg("t_end") = 0.0)
      .def("stop", &VirtualBench::stop)
      .def_property_readonly("running", &VirtualBench::running);
  m.def("bench_run", &bench_run, py::arg("config"), py::arg("uri"),
        py::arg("controller") = py::none(), py::arg("duration") = 0.0, py::arg("lockstep") = true,
        py::arg("meta") = py::none(), py::arg("params") = "");
  m.def("law_cost", &law_cost, py::arg("controller"), py::arg("n") = 10000);
}
