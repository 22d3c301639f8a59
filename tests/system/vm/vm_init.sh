#!/bin/busybox sh
# /init of the SocketCAN test VM (see run_vm_test.sh). Prints KART-VM-TEST: PASS or FAIL, then powers off.
/bin/busybox --install -s /bin
export PATH=/bin:/usr/bin
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev 2>/dev/null
FAILS=""
fail() { echo "KART-VM: FAIL: $*"; FAILS="$FAILS|$*"; }
finish() {
  echo "KART-VM: uptime at the end: $(cut -d' ' -f1 /proc/uptime) s"
  if [ -z "$FAILS" ]; then echo "KART-VM-TEST: PASS"; else echo "KART-VM-TEST: FAIL $FAILS"; fi
  sync
  poweroff -f
}
# Waits (bounded) until `grep -q PATTERN FILE` holds.
wait_for() {
  i=0
  while ! grep -q "$1" "$2" 2>/dev/null; do
    i=$((i + 1))
    [ $i -gt 500 ] && return 1
    usleep 10000
  done
  return 0
}
# Waits (bounded) until FILE has N lines matching PATTERN.
wait_count() {
  i=0
  while [ "$(grep -c "$1" "$2" 2>/dev/null)" -lt "$3" ]; do
    i=$((i + 1))
    [ $i -gt 3000 ] && return 1
    usleep 10000
  done
  return 0
}
# Waits until N raw CAN receivers are registered on interface IF (candump, the probe): no sleeping on luck.
wait_receivers() {
  i=0
  while [ "$(grep -c " $1 " /proc/net/can/rcvlist_all 2>/dev/null)" -lt "$2" ]; do
    i=$((i + 1))
    [ $i -gt 500 ] && return 1
    usleep 10000
  done
  return 0
}

for m in $(cat /modules/order); do
  insmod /modules/$m || fail "insmod $m"
done
ip link add dev vcan0 type vcan && ip link set up vcan0 || fail "cannot create vcan0"
ip link add dev vcan1 type vcan && ip link set up vcan1 || fail "cannot create vcan1"
[ -n "$FAILS" ] && finish

# 1. open errors
kart-can-probe open --bus socketcan:nonexistent0 > /tmp/open.txt 2>&1
rc=$?
cat /tmp/open.txt
[ $rc -ne 0 ] && grep -q "no network interface named 'nonexistent0'" /tmp/open.txt || fail "nonexistent interface error"
kart-can-probe open --bus socketcan:vcan0 || fail "cannot open socketcan:vcan0"

# 2. frames on the bus match the DBC
candump -L vcan0 > /tmp/send.log &
dump=$!
wait_receivers vcan0 1 || fail "candump did not start"
kart-can-probe send-commands --bus socketcan:vcan0 --dbc /kart.dbc --rate-hz 50 --count 25 \
  --speed-mps 4.5 --steering-rad -0.12 --source-seq 0 || fail "send-commands"
kill $dump
wait $dump
echo "KART-VM: candump saw $(wc -l < /tmp/send.log) frames; first: $(head -1 /tmp/send.log)"
# By hand from kart.dbc: steering -0.12 rad = -1200 = FB50 (50 FB), 4.5 m/s = 4500 = 1194 (94 11), brake 00,
# Mode 1 | counter 0 << 4 = 01, source 00; byte 7 is the CRC (checked by check-log).
head -1 /tmp/send.log | grep -q " vcan0 100#50FB9411000100" || fail "first frame differs from the hand-worked bytes"
kart-can-probe check-log --dbc /kart.dbc --log /tmp/send.log --expect-count 25 \
  --speed-mps 4.5 --steering-rad -0.12 --source-seq 0 || fail "check-log"

# 3 and 4. the watchdog: commands by canplayer and garbage by cansend on vcan0, setpoints from the probe on vcan1
# The command stream: 25 frames 20 ms apart, replayed by canplayer (can-utils) with the log's timing.
kart-can-probe print-commands --dbc /kart.dbc --count 25 --speed-mps 3.0 --steering-rad 0.05 \
  --log-interface vcan0 --period-ms 20 > /tmp/cmds.log
candump -L vcan0 vcan1 > /tmp/wd.log &
dump=$!
wait_receivers vcan1 1 || fail "candump did not start on vcan1"
kart-can-probe watchdog --bus socketcan:vcan0 --out-bus socketcan:vcan1 --dbc /kart.dbc --timeout-ms 150 \
  --rate-hz 50 --duration-s 4 --arm-on-first-command > /tmp/wd.txt 2>&1 &
probe=$!
wait_for WATCHDOG-START /tmp/wd.txt || fail "the watchdog probe did not start"
wait_receivers vcan0 2 || fail "the watchdog probe is not listening on vcan0"
canplayer -I /tmp/cmds.log || fail "canplayer"
wait_for "WATCHDOG-STATE.*armed -> tripped" /tmp/wd.txt || fail "the watchdog did not trip"
cansend vcan0 100#0011223344556677   # bad CRC
cansend vcan0 100#0011               # bad length
cansend vcan0 123#00                 # unknown id
cansend vcan0 12345678#0000C738      # unknown extended id
wait $probe
kill $dump
wait $dump
cat /tmp/wd.txt
kart-can-probe check-trip --dbc /kart.dbc --log /tmp/wd.log --in-if vcan0 --out-if vcan1 --timeout-ms 150 \
  --period-ms 20 || fail "check-trip"
grep -q "WATCHDOG rx=29 valid=25 unknown_id=2 bad_length=1 bad_crc=1 repeated_counter=0 bad_value=0 trips=1 " \
  /tmp/wd.txt || fail "watchdog counters"
grep -q "final_state=latched cause=no_command bus_errors=0" /tmp/wd.txt || fail "watchdog final state"

# 5. the driver participant on vcan2. DDS runs on the loopback (and shared memory) of the VM only. Its watchdog
# timeout is 0.5 s here (0.15 s on the kart): DDS inside an emulated CPU is slow, and step 3 already times the
# watchdog's 150 ms on the bus.
ip link set up lo || fail "cannot bring up lo"
mkdir -p /dev/shm && mount -t tmpfs -o size=256m shm /dev/shm || fail "cannot mount /dev/shm"
ip link add dev vcan2 type vcan && ip link set up vcan2 || fail "cannot create vcan2"
export KART_PROFILES=/profiles HOME=/tmp
kart-can-probe print-feedback --dbc /kart.dbc --count 6000 --speed-mps 0 --log-interface vcan2 --period-ms 20 \
  > /tmp/fb.log
candump -L vcan2 > /tmp/drv.log &
dump=$!
wait_receivers vcan2 1 || fail "candump did not start on vcan2"
kart-driver driver --no-lidar --can socketcan:vcan2 --watchdog-timeout-s 0.5 --max-command-age-s 1.0 \
  > /tmp/drv.txt 2>&1 &
drv=$!
wait_receivers vcan2 2 || fail "the driver is not listening on vcan2"
canplayer -I /tmp/fb.log &
feedback=$!
kart-driver topic pub rt/kart/cmd --live --rate-hz 20 --count 0 --timeout-s 120 > /tmp/pub.txt 2>&1 &
pub=$!
# A re-arm is refused until 3 fresh commands have arrived: asked again until the driver says it re-armed (bounded).
i=0
until grep -q "re-arm from kart request: accepted" /tmp/drv.txt; do
  i=$((i + 1))
  [ $i -gt 10 ] && { fail "the driver never re-armed"; break; }
  kart-driver request rearm --timeout-s 20 >> /tmp/req.txt 2>&1
done
# Driving: 50 of its frames in mode AUTONOMOUS (byte 5: counter << 4 | stop request << 3 | mode 1), then the
# commands stop.
wait_count "vcan2 100#[0-9A-F]\{10\}[0-9A-F]1" /tmp/drv.log 50 || fail "the driver did not drive"
kill -INT $pub
wait $pub || fail "topic pub"
wait_for "TRIPPED: no_command" /tmp/drv.txt || fail "the driver's watchdog did not trip when the commands stopped"
wait_for "watchdog latched: no_command" /tmp/drv.txt || fail "the driver did not latch"
kill -INT $drv
wait $drv || fail "the driver did not exit cleanly on SIGINT"
kill $feedback $dump
wait $feedback $dump
cat /tmp/req.txt; tail -2 /tmp/pub.txt; cat /tmp/drv.txt
kart-can-probe check-driver --dbc /kart.dbc --log /tmp/drv.log --if vcan2 --speed-mps 6.85 --period-ms 20 \
  --slack-ms 30 || fail "check-driver"
grep -q "1 trips, 1 re-arms" /tmp/drv.txt || fail "the driver's counters"
finish
