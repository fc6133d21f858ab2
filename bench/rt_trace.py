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
and per thread its page faults, memory system calls and mmap-lock acquisitions."""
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
    cpu = ls[i][1]
    fired = [t for t in wakings[loop] if dl - 0.0005 <= t <= wake]
    fired_us = (fired[-1] - dl) * 1e6 if fired else float("nan")
    parts = []
    if late >= late_us:
        h = held(cpu, fired[-1] if fired else dl, wake)
        if fired_us > late / 2:
            cause = "the loop's timer fired %.0f us late" % fired_us
        elif h and h[0][0] == "the loop":
            cause = "the loop on its CPU, slow to return from its sleep"
        else:
            cause = "the loop's CPU held by " + (h[0][0] if h else "?")
        causes["late wake-up: " + re.sub(r" \(\d+\)$", "", re.sub(r"\d+ us late", "late", cause))] += 1
        parts.append("woke %.0f us late: timer at %+.0f us, then CPU %d held by %s" % (late, fired_us, cpu, fmt(h)))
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
    print("period %5d: %s; the view's threads from 5 ms before: %s, %d page faults" % (
        ks[j], "; ".join(parts), ", ".join("%d %s" % (v, k) for k, v in vs.items()) or "no syscall", vf))
print("# %d sample wake-ups traced: %d later than %.0f us, %d overruns" % (len(idx), n_late, late_us, n_over))
for c, n in causes.most_common():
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
