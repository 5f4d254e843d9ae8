#!/usr/bin/env bash
# The layer check (`make layers`, run by `make test`): who may include whom, read from the
# #include lines of rt/ ipc/ control/ drivers/. The rules are the table below, one row each.
# Usage: tools/layers.sh [ROOT]   ROOT defaults to the tree this script is in.
# Prints each violation as FILE:LINE: #include X: RULE: why; exits 1 if any rule that fails is
# broken. Rows marked "pending" print their violations but do not fail (known debt, named issue).
set -uo pipefail
root=${1:-"$(dirname "$0")/.."}
cd "$root" || { echo "layers: cannot enter $root" >&2; exit 2; }

# An include of the emulated world: any *_emu/ directory (drivers/hand_emu, drivers/falcon_emu)
# or a world directory or header (issue 10 §1 gives the world its own box).
WORLD='^"([^"]*/)?([a-z0-9_]+_emu/|world[/._])'
# An emulator's own headers (drivers/*_emu/): the world (rt/world/) is their only user in rt/.
EMU='^"([^"]*/)?[a-z0-9_]+_emu/'
# The product: rt/ substrate, ipc/, control/, drivers/; not the applications, emulators or world.
PRODUCT='^(rt|ipc|control|drivers)/'
NOT_PRODUCT='^rt/(app|teleopd)/|^drivers/[a-z0-9_]+_emu/|(^|/)world/'

names=() modes=() scopes=() excepts=() denies=() allows=() whys=()
# rule NAME MODE(fail|pending) FILES(ERE on path) EXCEPT(ERE on path) DENY(ERE on the include,
#      quotes or brackets included) ALLOW(ERE; a denied include matching it passes) WHY
rule() {
    names+=("$1") modes+=("$2") scopes+=("$3") excepts+=("$4") denies+=("$5") allows+=("$6") whys+=("$7")
}
#    name            mode     files           except         deny            allow
rule world-free      fail     "$PRODUCT"      "$NOT_PRODUCT" "$WORLD"        '' \
     'product code never includes the emulated world'
rule control-pure    fail     '^control/'     ''             '.'             '^("control/[^"]+"|<[a-z0-9_]+>|<Eigen/[A-Za-z]+>)$' \
     'control/ includes only the C++ standard library (<name>), Eigen and control/'
rule rt-vocabulary   fail     '^(drivers|ipc)/' ''           '^"rt/'         '^"rt/(time|step)\.hpp"$' \
     'drivers/ and ipc/ take from rt/ only its vocabulary, rt/time.hpp and rt/step.hpp'
rule rt-substrate    fail     '^rt/'          '^rt/(app|teleopd|world)/' '^"rt/(app|teleopd)/' '' \
     'the rt/ substrate includes nothing of the applications (rt/app, rt/teleopd)'
rule app-world-free  fail     '^rt/app/'      ''             "$WORLD"        '' \
     'the application (rt/app) never includes the emulated world or an emulator (issue 10 §1)'
# teleopd assembles a box: with emulated devices it builds the world first, through rt/world only.
rule teleopd-via-world fail   '^rt/teleopd/'  ''             "$EMU"          '' \
     'teleopd builds the emulated world through rt/world, never from an emulator directly'

failed=0 pending=0
include_re='^[[:space:]]*#[[:space:]]*include[[:space:]]*([<"][^>"]*[>"])'
while IFS= read -r hit; do
    file=${hit%%:*}; rest=${hit#*:}; line=${rest%%:*}; text=${rest#*:}
    [[ $text =~ $include_re ]] || continue
    inc=${BASH_REMATCH[1]}
    for i in "${!names[@]}"; do
        [[ $file =~ ${scopes[i]} ]] || continue
        [[ -n ${excepts[i]} && $file =~ ${excepts[i]} ]] && continue
        [[ $inc =~ ${denies[i]} ]] || continue
        [[ -n ${allows[i]} && $inc =~ ${allows[i]} ]] && continue
        if [ "${modes[i]}" = fail ]; then
            echo "$file:$line: #include $inc: ${names[i]}: ${whys[i]}"
            failed=$((failed + 1))
        else
            echo "pending $file:$line: #include $inc: ${names[i]}: ${whys[i]}"
            pending=$((pending + 1))
        fi
    done
done < <(find rt ipc control drivers -type f \( -name '*.hpp' -o -name '*.cpp' -o -name '*.h' \) 2>/dev/null | sort |
         xargs -r grep -HnE '^[[:space:]]*#[[:space:]]*include')

echo "layers: ${#names[@]} rules, $failed violations, $pending pending"
[ "$failed" -eq 0 ]
