#!/usr/bin/env bash
# modules.sh MODDIR NAME...: prints the .ko paths (relative to MODDIR) to insmod for the named
# modules, dependencies first, each once. Debian's package ships no modules.dep (depmod makes it at
# install time), so the dependencies are read from each module's own .modinfo "depends=" field.
set -euo pipefail
moddir=$1; shift
declare -A path seen
while IFS= read -r ko; do
  n=${ko##*/}; n=${n%.ko}; path[${n//-/_}]=$ko
done < <(cd "$moddir" && find kernel -name '*.ko')
order=()
visit() {
  local n=${1//-/_}
  [ -n "${seen[$n]:-}" ] && return 0
  seen[$n]=1
  if [ -z "${path[$n]:-}" ]; then
    grep -q "/${1}.ko\$\|/${n}.ko\$" "$moddir/modules.builtin" 2>/dev/null && return 0
    echo "modules.sh: no module '$1' in $moddir and not built in" >&2; return 1
  fi
  local deps
  deps=$(objcopy -O binary --only-section=.modinfo "$moddir/${path[$n]}" /dev/stdout | tr '\0' '\n' | sed -n 's/^depends=//p')
  local d
  for d in ${deps//,/ }; do visit "$d"; done
  order+=("${path[$n]}")
}
for m in "$@"; do visit "$m"; done
printf '%s\n' "${order[@]}"
