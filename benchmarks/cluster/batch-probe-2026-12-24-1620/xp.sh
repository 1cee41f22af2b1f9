export RAY_AUTH_TOKEN_PATH=/tmp/xp/token RAY_USAGE_STATS_ENABLED=0
ray start --head --port=47811 --num-cpus=2 --include-dashboard=false --temp-dir=/tmp/xp/ray --disable-usage-stats --object-store-memory=$((500<<20)) > /dev/null 2>&1
run() { rm -rf /tmp/xp/out; s=$(date +%s.%N); env $1 python -m undemon.cli.infer depth /tmp/undemon-bench-ray/images --out /tmp/xp/out --ray 127.0.0.1:47811 > /tmp/xp/last.txt 2>&1; e=$(date +%s.%N); echo "$1 $(echo "$e - $s" | bc) s"; }
run "XB=0 XF=0"
for v in "XB=0 XF=0" "XB=32 XF=1" "XB=32 XF=0" "XB=16 XF=1" "XB=16 XF=1" "XB=32 XF=0" "XB=32 XF=1" "XB=0 XF=0"; do run "$v"; done
ray stop --force > /dev/null 2>&1
