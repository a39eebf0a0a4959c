# Helpers the benchmark scripts source: the domain allocator, a free TCP port, a process's CPU time.

lease_domain() {  # the allocator every test and run uses (libs/launch/lease.hpp), below the ephemeral ports
  local dir=${MERIDIAN_LOCK_DIR:-/tmp/meridian-locks} d fd
  mkdir -p "$dir"
  for d in $(seq 20 100 | shuf); do
    exec {fd}>"$dir/domain-$d"
    if flock -n "$fd"; then leased=$d; return 0; fi
    exec {fd}>&-
  done
  echo "bench: every DDS domain is held" >&2
  exit 1
}
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
cpu_s() { awk '{ print ($14 + $15) / '"$(getconf CLK_TCK)"' }' "/proc/$1/stat"; }  # user + system seconds
