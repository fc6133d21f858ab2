// view_fake_events.js -- the view's event stream made up in the page itself,
// for bench/view_jitter.sh's kind "static": the console's page (a copy of
// plugin/view/page.html with this script put before its own) opened from a
// file, drawing what it would draw against a bench -- a meta event, the end
// of an empty history, one live sample every 50 ms (the view's live rate),
// a status event a second -- with no server and no socket: what browsers
// cost a machine when no view is running.
"use strict";
(function () {
  const F = 16; // the fields of a sample (ht_view_sample)
  function sample(t) {
    const s = new Array(F).fill(0);
    const w = 2 * Math.PI * t / 60;
    s[0] = t;
    s[1] = 322 + 0.4 * Math.sin(w) + 0.05 * Math.sin(37 * w); // T_engine
    s[2] = 322; // T_ref
    s[3] = 310 + 2 * Math.sin(w / 3); // T_radiator
    s[4] = 1500 + 400 * Math.sin(w); // fan
    s[5] = 2200 + 150 * Math.cos(w); // pump
    s[6] = 5 + 2 * Math.sin(w); // u_fan
    s[7] = 6 + Math.cos(w); // u_pump
    s[8] = 0.5 + 0.4 * Math.sin(w); // duty fan
    s[9] = 0.6 + 0.3 * Math.cos(w); // duty pump
    s[10] = 12000; // heater
    s[11] = 900 + 200 * Math.sin(w); // hydraulic
    s[12] = 40 + 20 * Math.random(); // late
    s[13] = 0; s[14] = 0; s[15] = t % 1 < 0.5 ? 5 : 10;
    return s;
  }
  class FakeEventSource {
    constructor() {
      this.h = {};
      setTimeout(() => this.start(), 0);
    }
    addEventListener(name, f) { (this.h[name] = this.h[name] || []).push(f); }
    emit(name, d) { for (const f of this.h[name] || []) f({ data: JSON.stringify(d) }); }
    start() {
      this.emit("meta", { title: "test01", controller: "pid", params: "made up", source: "static", control: false });
      this.emit("histend", {});
      const t0 = performance.now();
      let n = 0;
      setInterval(() => { ++n; this.emit("live", [sample((performance.now() - t0) / 1000)]); }, 50);
      setInterval(() => this.emit("status", { p50_us: 40, p99_us: 100, lost: 0, seen: n, clients: 1 }), 1000);
    }
  }
  window.EventSource = FakeEventSource;
})();
