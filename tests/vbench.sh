# vbench.sh -- sourced by the shell tests that serve a virtual bench on loopback.

# A free TCP port on 127.0.0.1 (a random high one when python3 cannot bind).
ht_free_port() {
  "${HT_PY:-python3}" -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])' 2>/dev/null ||
    echo $((20000 + RANDOM % 20000))
}

# ht_vbench_wait ERRFILE: waits up to 5 s for the virtual bench whose stderr
# is ERRFILE to say it is listening; 0 when it does, 1 when it did not.
ht_vbench_wait() {
  for _ in $(seq 1 100); do
    grep -q "listening on" "$1" 2>/dev/null && return 0
    sleep 0.05
  done
  return 1
}
