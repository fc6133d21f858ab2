"""rt_trace.py THREADS TRACE LATE_US -- bench/rt_trace.sh's reading of one traced run.

THREADS: "TID bench|vbench NAME" a line, the bench's loop first; TRACE: `perf script -F
comm,tid,cpu,time,event,trace` of sched_switch, sched_waking, the threads' raw syscalls, user page
faults and mmap-lock acquisitions.  The loop's sample wake-ups are the exits of clock_nanosleep
followed by the 12-byte read request; their deadlines are on a 10 ms grid (its phase: the 2nd
percentile of wake-up time - k h).  For every wake-up later than LATE_US and every period whose
work ends after the next deadline (an overrun), one line says when the loop's timer fired, what
held its CPU until it ran, how long the exchange with the virtual bench took (from the loop's read
request to the last answer) and, when that was long, the longest wait for a CPU within it (of the
virtual bench woken by a request, or of the loop woken by an answer) and what held that CPU; then the count of late wake-ups and overruns by cause,
and per thread its page faults, memory system calls and mmap-lock acquisitions.

PROFILE (optional, rt_trace.sh --profile): `perf script -F tid,time,period,ip,sym,dso` of a
cpu-clock recording of the bench's threads with call chains, one sample per 50 us of a thread's
CPU time.  For every period reported: how long the loop's thread ran in it (from the scheduler's
switches), how many samples that time holds and where they were (the leaf function, and the
hydrotherm function nearest the leaf), and the longest stretch of the loop's running time
without a sample: a stretch much longer than 50 us is time the thread was on its CPU by the
guest's account but the CPU's clock interrupt did not come (the virtual CPU was not run by the
host, or interrupts were off); the count of periods by that verdict ends the report.
ALL (with PROFILE): `perf script -F comm,tid,cpu,time,ip,sym,dso` of every CPU's cpu-clock, one
sample per 200 us: for a timer of the loop that fired late, where its CPU was when the interrupt
came at last (the first sample there from the timer's firing on; its perf hrtimer was due as
long as the loop's): in user space, where interrupts are on, the delay is the host's (it did not
run the virtual CPU); in the kernel, interrupts off there or the host.  And per CPU the stretches
longer than 1 ms between two of its samples while the loop ran (its clock interrupt did not
come: the host did not run that virtual CPU, or its interrupts were off), how many began in user
space (the host's), and which of them fall in a period reported above."""
import bisect
import collections
import re
import sys

H = 0.01
NR_MEM = {9: "mmap", 10: "mprotect", 11: "munmap", 12: "brk", 25: "mremap", 28: "madvise"}

threads, role = {}, {}
for line in open(sys.argv[1]):
    tid, r, name = line.split(None, 2)
    threads[int(tid)] = name.strip()
    role[int(tid)] = r
loop = next(iter(threads))
late_us = float(sys.argv[3])
SAMPLE = 50e-6  # rt_trace.sh --profile: one sample per 50 us of CPU time
prof = []  # (t, tid, [(sym, dso)] leaf first)
if len(sys.argv) > 4:
    cur = None
    for line in open(sys.argv[4]):
        if not line.strip():
            cur = None
            continue
        if not line[0].isspace():
            tid, t = line.split()[:2]
            cur = (float(t.rstrip(":")), int(tid), [])
            prof.append(cur)
        elif cur is not None:
            parts = line.split(None, 1)
            rest = parts[1] if len(parts) > 1 else ""
            m = re.match(r"(.*) \((.*)\)\s*$", rest)
            cur[2].append((m.group(1), m.group(2).rsplit("/", 1)[-1]) if m else (rest.strip(), "?"))
    prof.sort()
allcpu = collections.defaultdict(list)  # cpu -> [(t, comm, sym, dso)]
if len(sys.argv) > 5:
    rxa = re.compile(r"^\s*(.*?)\s+(\d+)\s+\[(\d+)\]\s+([0-9.]+):\s+\S+\s+(.*) \((.*)\)\s*$")
    for line in open(sys.argv[5]):
        m = rxa.match(line)
        if m:
            allcpu[int(m.group(3))].append((float(m.group(4)), m.group(1), m.group(5).split()[-1] if m.group(5).split() else "?",
                                            m.group(6).rsplit("/", 1)[-1]))
    for v in allcpu.values():
        v.sort()
irq_back = collections.Counter()


def came_back(cpu, t):
    """where CPU was when the interrupts came back at t (the first sample within 100 us)"""
    v = allcpu.get(cpu)
    if not v:
        return None
    i = bisect.bisect_left(v, (t - 20e-6,))
    if i >= len(v) or v[i][0] > t + 100e-6:
        return None
    ts, comm, sym, dso = v[i]
    user = "kernel" not in dso
    irq_back["in user space (the host did not run the virtual CPU)" if user else "in the kernel"] += 1
    return "%s %s (%s)" % ("the interrupt came in user space of" if user else "the interrupt came in the kernel in",
                           comm if user else sym, comm if not user else dso)


prof_t = [p[0] for p in prof if p[1] == loop]
prof_loop = [p for p in prof if p[1] == loop]

rx = re.compile(r"^\s*(.*?)\s+(\d+)\s+\[(\d+)\]\s+([0-9.]+):\s+(\S+):\s*(.*)$")
ev = []
for line in open(sys.argv[2]):
    m = rx.match(line)
    if m:
        ev.append((float(m.group(4)), int(m.group(3)), m.group(1), int(m.group(2)), m.group(5), m.group(6)))
ev.sort()
switches = collections.defaultdict(list)  # cpu -> [(t, prev pid, prev comm, next pid, next comm)]
wakings = collections.defaultdict(list)  # pid -> [t]
for e in ev:
    if e[4] == "sched:sched_switch":
        m = re.search(r"prev_comm=(.*?) prev_pid=(\d+).*next_comm=(.*?) next_pid=(\d+)", e[5])
        switches[e[1]].append((e[0], int(m.group(2)), m.group(1), int(m.group(4)), m.group(3)))
    elif e[4] == "sched:sched_waking":
        m = re.search(r"pid=(\d+)", e[5])
        wakings[int(m.group(1))].append(e[0])


def who(pid, comm):
    if pid == loop:
        return "the loop"
    if pid in threads:
        return ("view thread " if role[pid] == "bench" else "virtual bench ") + threads[pid]
    return "idle" if pid == 0 else "%s (%d)" % (comm, pid)


def held(cpu, a, b):
    """what ran on cpu within [a, b], longest first"""
    acc, cur, since = collections.Counter(), None, a
    for t, pp, pc, np, nc in switches[cpu]:
        if t > b:
            break
        if t < a:
            cur = (np, nc)
            continue
        acc[(pp, pc)] += t - since
        since, cur = t, (np, nc)
    if cur:
        acc[cur] += b - since
    return [(who(*k), v) for k, v in acc.most_common()]


def running_in(pid, a, b):
    """the CPU and the time pid was switched in first within [a, b]"""
    best = None
    for cpu, sw in switches.items():
        for t, pp, pc, np, nc in sw:
            if a <= t <= b and np == pid and (best is None or t < best[1]):
                best = (cpu, t)
                break
    return best


def fmt(h):
    return ", ".join("%s %.0f us" % (n, 1e6 * t) for n, t in h[:3] if t > 5e-6) or "nothing traced"


def loop_runs(a, b):
    """the stretches of [a, b] the loop's thread was on a CPU"""
    out = []
    for cpu, sw in switches.items():
        on = None
        for t, pp, pc, np, nc in sw:
            if t > b:
                break
            if np == loop:
                on = t
            elif pp == loop:
                if on is not None and t > a:
                    out.append((max(on, a), t))
                on = None
        if on is not None and on < b:
            out.append((max(on, a), b))
    return sorted(out)


def where(frames):
    """the leaf, and the hydrotherm function nearest it"""
    leaf = frames[0][0] if frames else "?"
    own = next((f for f, d in frames if d == "hydrotherm"), None)
    return leaf + (" < " + own if own and own != leaf else "")


verdicts = collections.Counter()


def profile(a, b):
    """the loop's CPU profile within [a, b]: one clause"""
    runs = loop_runs(a, b)
    ran = sum(y - x for x, y in runs)
    i0, i1 = bisect.bisect_left(prof_t, a), bisect.bisect_right(prof_t, b)
    mine = prof_loop[i0:i1]
    gap, gap_at = 0.0, None
    for x, y in runs:  # the longest running stretch without a sample
        ts = [x] + [p[0] for p in mine if x <= p[0] <= y] + [y]
        for u, v in zip(ts, ts[1:]):
            if v - u > gap:
                gap, gap_at = v - u, u
    top = collections.Counter(where(p[2]) for p in mine).most_common(3)
    if gap > 10 * SAMPLE and gap > ran / 2:
        verdicts["ran mostly without a clock interrupt (the host did not run the virtual CPU, or interrupts off)"] += 1
    elif len(mine) * SAMPLE > 1e-3:
        verdicts["ran > 1 ms of sampled CPU time (its own work)"] += 1
    else:
        verdicts["ran < 1 ms, sampled"] += 1
    return "the loop ran %.0f us in it, %d samples (%.0f us): %s; longest running stretch without a sample %.0f us" % (
        1e6 * ran, len(mine), 1e6 * SAMPLE * len(mine),
        ", ".join("%s %d" % (w_, n_) for w_, n_ in top) or "none", 1e6 * gap)


ls = [e for e in ev if e[3] == loop and e[4].startswith("raw_syscalls")]
idx = [i for i, e in enumerate(ls[:-1]) if e[4] == "raw_syscalls:sys_exit" and e[5].startswith("NR 230 ")
       and ls[i + 1][5].startswith("NR 44 ") and ls[i + 1][5].split(", ")[2] == "c"]
if len(idx) < 10:
    sys.exit("rt_trace: %d sample wake-ups of the loop in the trace: too few to read" % len(idx))
w = [ls[i][0] for i in idx]
ks = [round((x - w[0]) / H) for x in w]
offs = sorted(x - k * H for x, k in zip(w, ks))
t0 = offs[len(offs) // 50] - 20e-6
vb_main = next((t for t in threads if role[t] == "vbench"), None)
causes = collections.Counter()
reported = []  # the periods reported: (deadline, the later of wake-up and end)
n_late = n_over = 0
for j, i in enumerate(idx):
    dl = t0 + ks[j] * H
    wake = w[j]
    end = next((e[0] for e in ls[i + 1:] if e[4] == "raw_syscalls:sys_enter" and e[5].startswith("NR 230 ")), None)
    if end is None:
        continue
    # the exchange: from the read request to the last answer before the period's end
    ex0 = ls[i + 1][0]
    ex1 = max((e[0] for e in ls[i + 1:] if e[0] <= end and e[5].startswith("NR 45 ") and e[4].endswith("exit")),
              default=ex0)
    late = (wake - dl) * 1e6
    over = end > dl + H
    if late < late_us and not over:
        continue
    n_late += late >= late_us
    n_over += over
    reported.append((dl, max(wake, end)))
    cpu = ls[i][1]
    fired = [t for t in wakings[loop] if dl - 0.0005 <= t <= wake]
    fired_us = (fired[-1] - dl) * 1e6 if fired else float("nan")
    parts = []
    if late >= late_us:
        h = held(cpu, fired[-1] if fired else dl, wake)
        # what the CPU ran while the timer was due and had not fired: idle is a
        # virtual CPU halted that the host did not wake, another thread one
        # with the interrupts off (or a virtual CPU the host did not run)
        before = held(cpu, dl, fired[-1]) if fired else []
        if fired_us > late / 2:
            cause = "the loop's timer fired %.0f us late, its CPU %s before" % (
                fired_us, "idle" if before and before[0][0] == "idle" else "running a thread")
        elif h and h[0][0] == "the loop":
            cause = "the loop on its CPU, slow to return from its sleep"
        else:
            cause = "the loop's CPU held by " + (h[0][0] if h else "?")
        causes["late wake-up: " + re.sub(r" \(\d+\)$", "", re.sub(r"\d+ us late", "late", cause))] += 1
        back = came_back(cpu, fired[-1]) if fired and fired_us > 200 else None
        parts.append("woke %.0f us late: timer at %+.0f us (until then CPU %d ran %s%s), then held by %s" % (
            late, fired_us, cpu, fmt(before), "; " + back if back else "", fmt(h)))
    if over:
        ex_us = (ex1 - ex0) * 1e6
        line = "overran by %.0f us: the exchange took %.0f us" % ((end - dl - H) * 1e6, ex_us)
        cause = "overrun: other"
        # the longest wait for a CPU, of the virtual bench woken by a request or
        # of the loop woken by an answer, within the exchange
        worst = None
        for pid, what in ((vb_main, "the virtual bench"), (loop, "the loop")):
            for t in wakings.get(pid, []):
                if not ex0 - 1e-4 <= t <= ex1:
                    continue
                ran = running_in(pid, t, ex1 + 1e-4)
                if ran and (worst is None or ran[1] - t > worst[0]):
                    worst = (ran[1] - t, what, t, ran[0])
        if worst and ex_us > 1000:
            wait, what, t, c = worst
            h = held(c, t, t + wait)
            line += "; %s, woken at %+.0f us, ran %.0f us later on CPU %d, held by %s" % (
                what, (t - ex0) * 1e6, wait * 1e6, c, fmt(h))
            if wait * 1e6 > ex_us / 2:
                cause = "overrun: %s's CPU held by %s" % (what, h[0][0] if h else "?")
        causes[re.sub(r" \(\d+\)$", "", cause)] += 1
        parts.append(line)
    vs = collections.Counter(NR_MEM.get(int(e[5].split()[1]), "other syscall") for e in ev
                             if e[3] in threads and role[e[3]] == "bench" and e[3] != loop
                             and dl - 0.005 <= e[0] <= end and e[4] == "raw_syscalls:sys_enter")
    vf = sum(1 for e in ev if e[3] in threads and role[e[3]] == "bench" and e[3] != loop
             and dl - 0.005 <= e[0] <= end and e[4].startswith("exceptions"))
    if prof:
        parts.append(profile(dl, end))
    print("period %5d: %s; the view's threads from 5 ms before: %s, %d page faults" % (
        ks[j], "; ".join(parts), ", ".join("%d %s" % (v, k) for k, v in vs.items()) or "no syscall", vf))
print("# %d sample wake-ups traced: %d later than %.0f us, %d overruns" % (len(idx), n_late, late_us, n_over))
for c, n in causes.most_common():
    print("#   %3d  %s" % (n, c))
if allcpu:
    a_, b_ = w[0], w[-1]
    print("# every CPU's clock interrupts over the %.1f s of the loop traced: stretches > 1 ms without one" % (b_ - a_))
    for cpu in sorted(allcpu):
        v = [x for x in allcpu[cpu] if a_ <= x[0] <= b_]
        gaps = [(y[0] - x[0], x) for x, y in zip(v, v[1:]) if y[0] - x[0] > 1e-3]
        user = sum(1 for g, x in gaps if "kernel" not in x[3])
        hit = 0
        for g, x in gaps:
            hit += any(x[0] < e1 and e0 < x[0] + g for e0, e1 in reported)
        print("#   CPU %d: %d stretches, %.1f ms in all, the longest %.1f ms; %d began in user space (the host's); "
              "%d overlap a period reported above" % (cpu, len(gaps), 1e3 * sum(g for g, _ in gaps),
                                                             1e3 * max([g for g, _ in gaps] or [0]), user, hit))
if irq_back:
    print("# the late timers (> 200 us), where their CPU was when the interrupt came:")
    for c, n in irq_back.most_common():
        print("#   %3d  %s" % (n, c))
if prof:
    print("# the loop's thread in those periods (its CPU profile):")
    for c, n in verdicts.most_common():
        if n:
            print("#   %3d  %s" % (n, c))
# while the loop ran: from its first traced sample to its last
a, b = w[0], w[-1]
print("# per thread over the %.1f s of the loop traced: page faults, memory system calls, mmap-lock acquisitions"
      % (b - a))
for t in threads:
    mine = [e for e in ev if e[3] == t and a <= e[0] <= b]
    pf = sum(1 for e in mine if e[4] == "exceptions:page_fault_user")
    mem = collections.Counter(NR_MEM[int(e[5].split()[1])] for e in mine
                              if e[4] == "raw_syscalls:sys_enter" and int(e[5].split()[1]) in NR_MEM)
    ml = sum(1 for e in mine if e[4] == "mmap_lock:mmap_lock_start_locking")
    print("#   %-7s %6d %-16s %5d faults, %s, %d mmap-lock" % (
        role[t], t, threads[t] + (" (the loop)" if t == loop else ""), pf,
        ", ".join("%d %s" % (v, k) for k, v in sorted(mem.items())) or "no memory syscall", ml))
