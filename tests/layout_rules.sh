#!/usr/bin/env bash
# The layout's rules, file by file (README, Layout): the core libraries know neither DDS nor the command line, the
# participants know no command line, and the command line reaches DDS only through the participants' framework.
# Programs of their own under a module's tools/ (the CAN probe) are command-line programs over the core.
# Usage: layout_rules.sh SOURCE_DIR. Exit 0 when every rule holds, 1 listing each file and include that breaks one.
set -u
root="${1:?usage: layout_rules.sh SOURCE_DIR}"
cd "$root" || exit 2
status=0
# check RULE PATTERN FILES...: every #include line of FILES matching PATTERN breaks RULE.
check() {
  local rule="$1" pattern="$2"
  shift 2
  local hits
  hits=$(grep -nHE "^[[:space:]]*#[[:space:]]*include[[:space:]]*[<\"]($pattern)" "$@" 2>/dev/null)
  if [ -n "$hits" ]; then
    echo "layout rule broken: $rule"
    echo "$hits" | sed 's/^/  /'
    status=1
  fi
}
core=()
for m in common lidar perception planning control can drive sim viz; do
  [ -d "src/$m" ] || continue
  while IFS= read -r f; do core+=("$f"); done < <(find "src/$m" -path "src/$m/tools" -prune -o \( -name '*.cpp' -o -name '*.hpp' \) -print)
done
while IFS= read -r f; do core+=("$f"); done < <(find include/kart -name '*.hpp')
participants=()
while IFS= read -r f; do participants+=("$f"); done < <(find src/participants \( -name '*.cpp' -o -name '*.hpp' \))
cli=()
while IFS= read -r f; do cli+=("$f"); done < <(find src/cli \( -name '*.cpp' -o -name '*.hpp' \))
[ ${#core[@]} -gt 0 ] && [ ${#participants[@]} -gt 0 ] && [ ${#cli[@]} -gt 0 ] || { echo "no sources under $root"; exit 2; }

check "a core library includes DDS (Fast DDS, generated messages or the participants' framework)" \
  'fastdds/|fastrtps/|[a-z_]+_msgs/msg/|framework/|participants/' "${core[@]}"
check "a core library includes the command line" 'CLI/|cli/|command\.hpp' "${core[@]}"
check "a participant includes the command line" 'CLI/|cli/|command\.hpp|participant_command\.hpp' "${participants[@]}"
check "the command line includes Fast DDS itself (it goes through the framework)" 'fastdds/|fastrtps/' "${cli[@]}"
[ $status -eq 0 ] && echo "layout rules hold: ${#core[@]} core, ${#participants[@]} participant and ${#cli[@]} command-line files"
exit $status
