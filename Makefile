# teleop firmware: one non-recursive Makefile.
#
# Conventions (nothing below needs editing when a file is added; a new directory needs its row):
#   library module  every directory (rt/ drivers/ control/ ipc/ tools/common/ tests/support/, and
#                   rt/world/, the emulated world outside the product) that holds .cpp
#                   files and no main.cpp; its .cpp files become build/<variant>/lib/<module>.a
#   program         every directory under rt/ tools/ that holds main.cpp; all .cpp files in it become
#                   build/bin/<dirname> (sanitizer variants: build/<variant>/bin/<dirname>)
#   test suite      tests/**/test_*.cpp, one CMocka binary each: build/tests/<name>
#                   suites named test_*_mt.cpp are concurrency suites and also run under TSan
#   link deps       deps.<dir> (table below) names the modules a directory uses directly; a program
#                   or suite links their transitive closure (suites also tests/support and
#                   -lcmocka, programs never). Archives link as one group: order is free.
#   suite tools     tools.<suite> names the programs a suite runs; they are built before it.
#   layers          tools/layers.sh checks who may include whom (its table); `make test` runs it.
#
# Variants: default (-O2), asan (ASan+UBSan), tsan (TSan), and fuzz (clang 14 libFuzzer, build/fuzz/,
# see "fuzzing" below). `make test` runs the first three and fuzz-check, building
# with -j<nproc> unless -j is given.

.DEFAULT_GOAL := all
SHELL := /bin/bash

CXX      ?= g++
CXXSTD   := -std=c++20
WARN     := -Wall -Wextra -Werror -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Wcast-align \
            -Wunused -Woverloaded-virtual -Wnull-dereference -Wformat=2
CPPFLAGS := -I. -isystem /usr/include/eigen3 -DTOML_HEADER_ONLY=0 -DTOML_SHARED_LIB=1 -MMD -MP
LDLIBS   := -lusb-1.0 -lsodium -ltomlplusplus -lpthread -lrt -ldl
SUITE_LDLIBS := -lcmocka $(LDLIBS)
# A module's own libraries, linked only into what links the module (teleopd never links libjpeg).
libs.tools/camera := -ljpeg
mod_libs = $(foreach m,$(1),$(libs.$(m)))

FLAGS.default := -O2 -g
FLAGS.asan    := -O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all
FLAGS.tsan    := -O1 -g -fno-omit-frame-pointer -fsanitize=thread
VARIANTS      := default asan tsan

# ---- link dependencies ------------------------------------------------------------------------
# Each directory that builds something (library module, program, test directory) has one row: the
# library modules it uses directly (includes from). The link takes the transitive closure, so a row
# never repeats what its modules already use. Rows must not form a cycle. A directory without a
# row stops the build, naming it. Header-only directories (rt/teleopd's exit codes, tests/control)
# are not modules and need not be listed.
deps.rt                     :=
deps.rt/config              := control
deps.rt/app                 := rt rt/config control ipc ipc/link drivers/barrett drivers/can drivers/falcon drivers/usb
deps.rt/world               := rt/app drivers/hand_emu drivers/falcon_emu
deps.ipc                    :=
deps.ipc/link               := rt
deps.control                :=
deps.drivers/can            := rt
deps.drivers/barrett        := drivers/can rt
deps.drivers/hand_emu       := drivers/barrett
deps.drivers/usb            := rt
deps.drivers/falcon         := drivers/usb rt
deps.drivers/falcon_emu     := drivers/falcon
deps.tools/common           := ipc
deps.tests/support          :=
deps.tools/experiment       :=
deps.tools/station          := ipc control tools/experiment
# programs
deps.rt/teleopd             := rt/app rt/world
deps.tools/bench-can        := drivers/hand_emu
deps.tools/bench-cap        := rt/world tests/support
deps.tools/bench-control    := control drivers/hand_emu rt/world tests/support
deps.tools/bench-falcon     := drivers/falcon_emu
deps.tools/bench-latency    := rt
deps.tools/bench-link       := rt/world tools/common
deps.tools/bench-ring       := ipc
deps.tools/teleop-demo      := tools/common rt/config drivers/hand_emu ipc ipc/link rt/world
deps.tools/teleop-keygen    := ipc/link
deps.tools/teleop-latency   := rt
deps.tools/teleop-linktest  := rt/app
deps.tools/teleop-plot      :=
deps.tools/teleop-telemetry := ipc ipc/link control
deps.tools/udp-relay        := ipc/link
deps.tools/teleop-ctl       := ipc control rt/config
deps.tools/teleop-hand-emu  := drivers/hand_emu
deps.tools/teleop-soak      := rt/world tests/support
deps.tools/teleop-experiment := tools/experiment rt/world
deps.tools/teleop-station   := tools/station rt/config
deps.tools/camera           :=
deps.tools/teleop-camera    := tools/camera rt/config
deps.tools/bench-station     := ipc ipc/link drivers/hand_emu tools/common tests/support
# test directories (each suite also links tests/support and -lcmocka)
deps.tests/rt               := rt
deps.tests/rt/config        := rt/config
deps.tests/rt/app           := rt/app rt/world
deps.tests/ipc              := ipc
deps.tests/ipc/link         := ipc/link
deps.tests/control          := control drivers/hand_emu
deps.tests/drivers/can      := drivers/can
deps.tests/drivers/barrett  := drivers/hand_emu
deps.tests/drivers/falcon   := drivers/falcon_emu
deps.tests/system           := rt/world tools/common
deps.tests/tools            :=
deps.tests/rt-tier          := drivers/hand_emu tools/common tools/camera
deps.tests/world            := rt/world
deps.tests/experiment       := tools/experiment
deps.tests/station          := ipc ipc/link drivers/hand_emu tools/common tools/experiment tools/camera tools/station rt/config
deps.tests/deploy           := tools/common ipc/link

# ---- programs a suite runs ----------------------------------------------------------------------
# Built (default variant, which is what every variant's suite runs) before the suite, in every variant.
tools.test_sys_teleopd_config := teleopd
tools.test_sys_teleopd_link   := teleopd udp-relay
tools.test_sys_teleopd_faults := teleopd
tools.test_sys_teleopd_starve := teleopd
tools.test_sys_teleopd_latency := teleopd
tools.test_link_relay         := udp-relay
tools.test_rt_latency_format  := teleop-latency
tools.test_ipc_telemetry_tool := teleop-telemetry
tools.test_sys_ctl            := teleopd teleop-ctl
tools.test_ipc_command_access := teleop-ctl
tools.test_experiment_run     := teleop-experiment
tools.test_station_browser    := teleopd teleop-station
tools.test_station_input      := teleopd teleop-station
tools.test_station_rig        := teleopd teleop-station
tools.test_station_camera     := teleop-camera teleop-station
tools.test_rt_camera          := teleop-camera
tools.test_station_foxglove   := teleop-station
tools.test_station_foxglove_interop := teleopd teleop-station
tools.test_station_origin     := teleopd teleop-station
# what `make install` installs (below) is what the staged-install suite installs
INSTALL_BINS := teleopd teleop-telemetry teleop-keygen teleop-latency teleop-plot teleop-ctl teleop-linktest teleop-station teleop-camera
tools.test_deploy_staged      := $(INSTALL_BINS)
tools.test_deploy_check       := teleopd
tools.test_deploy_journal     := teleopd teleop-telemetry
tools.test_deploy_linktest    := teleop-linktest
tools.test_deploy_canlog      := teleopd
tools.test_deploy_help         = $(PROGS)

# ---- discovery --------------------------------------------------------------------------------
SRC_ROOTS   := rt drivers control ipc tools tests
# (npm's node_modules, tests/station/foxglove-interop/, is another project's files, never ours to build)
ALL_CPP     := $(shell find $(SRC_ROOTS) -name node_modules -prune -o -name '*.cpp' -print 2>/dev/null | sort)
MAIN_CPP    := $(filter %/main.cpp,$(ALL_CPP))
PROG_DIRS   := $(patsubst %/,%,$(dir $(MAIN_CPP)))
TEST_CPP    := $(shell find tests -name node_modules -prune -o -name 'test_*.cpp' -print 2>/dev/null | sort)
FUZZ_CPP    := $(filter tests/fuzz/%,$(ALL_CPP))
LIB_CPP     := $(filter-out $(TEST_CPP) $(FUZZ_CPP) $(addsuffix /%,$(PROG_DIRS)),$(ALL_CPP))
LIB_MODULES := $(sort $(patsubst %/,%,$(dir $(LIB_CPP))))
PROGS       := $(notdir $(PROG_DIRS))
SUITES      := $(basename $(notdir $(TEST_CPP)))
MT_SUITES   := $(filter %_mt,$(SUITES))

# the modules a directory links: the closure of its row, only modules that exist
closure   = $(sort $(foreach m,$(1),$(m) $(call closure,$(deps.$(m)))))
link_mods = $(filter $(LIB_MODULES),$(call closure,$(deps.$(1))))
suite_dir = $(patsubst %/,%,$(dir $(filter %/$(1).cpp,$(TEST_CPP))))
SUITE_DIRS := $(sort $(foreach s,$(SUITES),$(call suite_dir,$(s))))
$(foreach d,$(LIB_MODULES) $(PROG_DIRS) $(SUITE_DIRS),$(if $(filter undefined,$(origin deps.$(d))),\
  $(error Makefile: no row deps.$(d): list the library modules $(d) uses directly)))

# ---- per-variant rules ------------------------------------------------------------------------
# $(1) variant, $(2) output root
define variant_rules
$(2)/obj/%.o: %.cpp
	@mkdir -p $$(@D)
	@echo "  CXX [$(1)] $$<"
	@$$(CXX) $$(CXXSTD) $$(WARN) $$(FLAGS.$(1)) $$(CPPFLAGS) -c $$< -o $$@

$(2)/lib/%.a:
	@mkdir -p $$(@D)
	@rm -f $$@
	@ar crs $$@ $$^
endef

# a module's own sources are the .cpp directly inside it (not in subdirectories)
own_cpp = $(foreach f,$(LIB_CPP),$(if $(filter $(1),$(patsubst %/,%,$(dir $(f)))),$(f)))

# $(1) variant, $(2) output root, $(3) bin dir, $(4) program dir
define prog_rule
$(3)/$(notdir $(4)): $(patsubst %.cpp,$(2)/obj/%.o,$(filter $(4)/%,$(ALL_CPP))) \
                     $(foreach m,$(call link_mods,$(4)),$(2)/lib/$(m).a)
	@mkdir -p $$(@D)
	@echo "  LD  [$(1)] $$@"
	@$$(CXX) $$(FLAGS.$(1)) -o $$@ $$(filter %.o,$$^) -Wl,--start-group $$(filter %.a,$$^) -Wl,--end-group $$(call mod_libs,$(call link_mods,$(4))) $$(LDLIBS)
endef

# $(1) variant, $(2) output root, $(3) suite name
define suite_rule
$(2)/tests/$(3): $(2)/obj/$(call suite_dir,$(3))/$(3).o \
                 $(foreach m,tests/support $(call link_mods,$(call suite_dir,$(3))),$(2)/lib/$(m).a) \
                 | $(addprefix build/bin/,$(tools.$(3)))
	@mkdir -p $$(@D)
	@echo "  LD  [$(1)] $$@"
	@$$(CXX) $$(FLAGS.$(1)) -o $$@ $$(filter %.o,$$^) -Wl,--start-group $$(filter %.a,$$^) -Wl,--end-group $$(call mod_libs,$(call link_mods,$(call suite_dir,$(3)))) $$(SUITE_LDLIBS)
endef

root.default := build
root.asan    := build/asan
root.tsan    := build/tsan
root.fuzz    := build/fuzz
bin.default  := build/bin
bin.asan     := build/asan/bin
bin.tsan     := build/tsan/bin

$(foreach v,$(VARIANTS) fuzz,$(eval $(call variant_rules,$(v),$(root.$(v)))))
$(foreach v,$(VARIANTS) fuzz,$(foreach m,$(LIB_MODULES),\
  $(eval $(root.$(v))/lib/$(m).a: $(patsubst %.cpp,$(root.$(v))/obj/%.o,$(call own_cpp,$(m))))))
$(foreach v,$(VARIANTS),$(foreach p,$(PROG_DIRS),$(eval $(call prog_rule,$(v),$(root.$(v)),$(bin.$(v)),$(p)))))
$(foreach v,$(VARIANTS),$(foreach s,$(SUITES),$(eval $(call suite_rule,$(v),$(root.$(v)),$(s)))))

BINS        := $(addprefix build/bin/,$(PROGS))
TESTS       := $(addprefix build/tests/,$(SUITES))
ASAN_TESTS  := $(addprefix build/asan/tests/,$(SUITES))
TSAN_TESTS  := $(addprefix build/tsan/tests/,$(MT_SUITES))
# What tests/run-suites.sh runs: the suites this Makefile knows, never a stale binary in build/.
RUN_TESTS      := $(addprefix default:,$(TESTS))
RUN_ASAN_TESTS := $(addprefix asan:,$(ASAN_TESTS))
RUN_TSAN_TESTS := $(addprefix tsan:,$(TSAN_TESTS))

-include $(shell find build -name '*.d' 2>/dev/null)

# ---- goals ------------------------------------------------------------------------------------
.PHONY: all deps deps-runtime layers test test-default test-asan test-tsan bench latency demo experiments clean install list suite

all: $(BINS) $(TESTS)

deps:
	@tools/deps.sh

# Who may include whom (tools/layers.sh holds the rules).
layers:
	@tools/layers.sh

# One build of everything test needs, in parallel: -j<nproc> unless the caller gave -j. Suites are
# then run one at a time by one script that prints each suite's CMocka result and a final tally.
NPROC := $(shell nproc 2>/dev/null || echo 2)
test: deps layers
	@$(MAKE) --no-print-directory $(if $(filter -j%,$(MAKEFLAGS)),,-j$(NPROC)) all $(ASAN_TESTS) $(TSAN_TESTS)
	@status=0; tests/run-suites.sh $(RUN_TESTS) $(RUN_ASAN_TESTS) $(RUN_TSAN_TESTS) || status=1; \
	 rt=0; $(MAKE) --no-print-directory test-rt || { rt=1; status=1; }; \
	 fz=0; $(MAKE) --no-print-directory fuzz-check || { fz=1; status=1; }; \
	 read p f < build/suites.tally; \
	 echo "make test ran the CMocka suites ($$p passed, $$f failed), the real-kernel tier ($$([ $$rt = 0 ] && echo PASS || echo FAIL)) and the fuzz corpora and targets ($$([ $$fz = 0 ] && echo PASS || echo FAIL))"; \
	 echo "total: $$((p + 2 - rt - fz)) passed, $$((f + rt + fz)) failed"; exit $$status

# The real-kernel tier: PREEMPT_RT, SocketCAN on vcan, netem, under qemu (docs/rt-tier.md).
.PHONY: test-rt
RT_BINS := $(addprefix build/bin/,teleopd teleop-hand-emu teleop-telemetry teleop-keygen teleop-latency teleop-camera) build/tests/test_rt_vcan \
           build/tests/test_rt_camera
test-rt: deps $(RT_BINS)
	@tools/rt-tier/run.sh

test-default: $(TESTS)
	@tests/run-suites.sh $(RUN_TESTS)

test-asan: $(ASAN_TESTS)
	@tests/run-suites.sh $(RUN_ASAN_TESTS)

test-tsan: $(TSAN_TESTS)
	@tests/run-suites.sh $(RUN_TSAN_TESTS)

# one suite in every variant it has: make suite S=test_spsc_ring_mt
suite: build/tests/$(S) build/asan/tests/$(S) $(if $(filter %_mt,$(S)),build/tsan/tests/$(S))
	@for b in $^; do echo "== $$b"; $$b || exit 1; done

BENCHES := $(filter build/bin/bench-%,$(BINS))
bench: deps $(BENCHES) build/bin/teleopd build/bin/teleop-station  # bench-station runs both
	@for b in $(BENCHES); do echo "== $$b"; $$b || exit 1; done

latency: deps build/bin/teleop-latency
	build/bin/teleop-latency -D 10 -m -q

# The simulated rig: slave and master teleopd over UDP on 127.0.0.1 (tools/teleop-demo/main.cpp).
DEMO_BINS := build/bin/teleopd build/bin/teleop-telemetry build/bin/teleop-plot build/bin/teleop-demo
demo: deps
	@$(MAKE) --no-print-directory $(DEMO_BINS)
	@build/bin/teleop-demo

# The station's screenshots in docs/station/ (docs/station.md): the browser suite, which writes
# them to build/station-shots/ in make test, told to write them there.
.PHONY: station-shots
station-shots: deps build/tests/test_station_browser
	STATION_SHOTS=$(CURDIR)/docs/station build/tests/test_station_browser

# The paper's Exp. 1 and Exp. 2 with simulated participants on the full stack (docs/experiments.md).
experiments: deps
	@$(MAKE) --no-print-directory build/bin/teleop-experiment
	@start=$$(date +%s); build/bin/teleop-experiment all --participants 10 --large 200 --seed 1 --out build/experiments && \
	  echo "make experiments: $$(( $$(date +%s) - start )) s (results in build/experiments/)"

# Install for the rig (docs/deploy.md): PREFIX for programs and docs, DESTDIR for staging. systemd
# reads sysusers.d/tmpfiles.d from /usr/lib and /usr/local/lib, so those go under PREFIX/lib for
# PREFIX=/usr or /usr/local and to /etc otherwise. The configs are root:teleop 0640 when the group
# exists (tmpfiles' z lines set the same at every boot). Without DESTDIR this is the real install:
# it then runs the installed teleop-setup (the teleop user, /etc/teleop's modes, udev and systemd
# reloaded), which a box that gets a copied stage runs by hand.
PREFIX  ?= /usr/local
DESTDIR ?=
SYSTEMD_LIB  := $(if $(filter /usr /usr/local,$(PREFIX)),$(PREFIX)/lib,/etc)
UDEV_RULES   := 99-novint-falcon.rules 99-teleop-cpu-dma-latency.rules 99-teleop-can.rules
CONFIG_FILES := master.toml slave.toml objects.toml
install: $(addprefix build/bin/,$(INSTALL_BINS))
	install -d $(DESTDIR)$(PREFIX)/bin $(DESTDIR)$(PREFIX)/sbin $(DESTDIR)$(PREFIX)/share/doc/teleop \
	           $(DESTDIR)/etc/systemd/system $(DESTDIR)/etc/udev/rules.d $(DESTDIR)/etc/teleop \
	           $(DESTDIR)$(SYSTEMD_LIB)/tmpfiles.d $(DESTDIR)$(SYSTEMD_LIB)/sysusers.d
	install -m 0755 $(addprefix build/bin/,$(INSTALL_BINS)) $(DESTDIR)$(PREFIX)/bin/
	install -m 0755 tools/deploy/teleop-can-setup $(DESTDIR)$(PREFIX)/sbin/
	sed 's|@SYSTEMD_LIB@|$(SYSTEMD_LIB)|' tools/deploy/teleop-setup > $(DESTDIR)$(PREFIX)/sbin/teleop-setup && \
	  chmod 0755 $(DESTDIR)$(PREFIX)/sbin/teleop-setup
	for u in teleopd-master.service teleopd-slave@.service teleop-can@.service; do \
	  sed 's|/usr/local|$(PREFIX)|g' tools/deploy/$$u > $(DESTDIR)/etc/systemd/system/$$u && \
	  chmod 0644 $(DESTDIR)/etc/systemd/system/$$u; done
	install -m 0644 $(addprefix tools/deploy/,$(UDEV_RULES)) $(DESTDIR)/etc/udev/rules.d/
	install -m 0644 tools/deploy/teleop.sysusers $(DESTDIR)$(SYSTEMD_LIB)/sysusers.d/teleop.conf
	install -m 0644 tools/deploy/teleop.conf.tmpfiles $(DESTDIR)$(SYSTEMD_LIB)/tmpfiles.d/teleop.conf
	for c in $(CONFIG_FILES); do [ -e $(DESTDIR)/etc/teleop/$$c ] || install -m 0640 tools/deploy/$$c $(DESTDIR)/etc/teleop/; done
	install -d $(DESTDIR)$(PREFIX)/share/doc/teleop/sources
	install -m 0644 docs/*.md $(DESTDIR)$(PREFIX)/share/doc/teleop/
	install -d $(DESTDIR)$(PREFIX)/share/teleop/station
	install -m 0644 tools/teleop-station/www/* $(DESTDIR)$(PREFIX)/share/teleop/station/
	install -m 0644 docs/sources/*.md $(DESTDIR)$(PREFIX)/share/doc/teleop/sources/
	if [ -z "$(DESTDIR)" ]; then $(PREFIX)/sbin/teleop-setup; \
	elif getent group teleop >/dev/null; then chgrp teleop $(DESTDIR)/etc/teleop $(addprefix $(DESTDIR)/etc/teleop/,$(CONFIG_FILES)) && \
	  chmod 0750 $(DESTDIR)/etc/teleop; fi

# The run-time libraries the installed programs need on a box that did not build them (docs/deploy.md).
deps-runtime:
	@tools/deps.sh --runtime

# ---- fuzzing (libFuzzer, clang 14; docs/faults.md, tests/fuzz/README.md) ------------------------
# Variant build/fuzz/: the product's modules compiled by clang with coverage and ASan+UBSan, one
# libFuzzer binary per tests/fuzz/fuzz_<surface>.cpp in build/fuzz/bin/. fuzzdeps.<target> names
# the modules a target uses directly (the closure is linked, as for suites).
FUZZ_CXX     ?= $(if $(findstring ccache,$(CXX)),ccache clang++-14,clang++-14)
FLAGS.fuzz   := -O1 -g -fno-omit-frame-pointer -fsanitize=fuzzer-no-link,address,undefined \
                -fno-sanitize-recover=undefined
build/fuzz/%: override CXX := $(FUZZ_CXX)
FUZZ_TARGETS := $(basename $(notdir $(filter tests/fuzz/fuzz_%.cpp,$(FUZZ_CPP))))
fuzzdeps.fuzz_puck          := drivers/barrett
fuzzdeps.fuzz_hand_stream   := drivers/hand_emu
fuzzdeps.fuzz_falcon_rx     := drivers/falcon
fuzzdeps.fuzz_falcon_usb    := drivers/falcon_emu
fuzzdeps.fuzz_link_decode   := ipc/link
fuzzdeps.fuzz_link_session  := ipc/link
fuzzdeps.fuzz_replay_window := ipc/link
fuzzdeps.fuzz_config        := rt/config
fuzzdeps.fuzz_telemetry     := ipc
fuzzdeps.fuzz_canlog        := drivers/can
fuzzdeps.fuzz_command       := ipc
fuzzdeps.fuzz_station       := tools/station
define fuzz_rule
build/fuzz/bin/$(1): build/fuzz/obj/tests/fuzz/$(1).o \
                     $(foreach m,$(filter $(LIB_MODULES),$(call closure,$(fuzzdeps.$(1)))),build/fuzz/lib/$(m).a)
	@mkdir -p $$(@D)
	@echo "  LD  [fuzz] $$@"
	@$$(CXX) $$(FLAGS.fuzz) -fsanitize=fuzzer -o $$@ $$(filter %.o,$$^) -Wl,--start-group $$(filter %.a,$$^) -Wl,--end-group $$(LDLIBS)
endef
$(foreach t,$(FUZZ_TARGETS),$(if $(filter undefined,$(origin fuzzdeps.$(t))),\
  $(error Makefile: no row fuzzdeps.$(t): list the library modules tests/fuzz/$(t).cpp uses directly)))
$(foreach t,$(FUZZ_TARGETS),$(eval $(call fuzz_rule,$(t))))
FUZZ_BINS := $(addprefix build/fuzz/bin/,$(FUZZ_TARGETS))

# make fuzz: every target for FUZZ_SECONDS (new inputs go to build/fuzz/corpus/<target>/, the
# committed seeds in tests/fuzz/corpus/<target>/ are read). fuzz-check (part of make test): replay
# every committed corpus, then fuzz each target for FUZZ_CHECK_SECONDS.
FUZZ_SECONDS       ?= 600
FUZZ_CHECK_SECONDS ?= 8
.PHONY: fuzz fuzz-build fuzz-check
fuzz-build: deps
	@$(MAKE) --no-print-directory $(if $(filter -j%,$(MAKEFLAGS)),,-j$(NPROC)) $(FUZZ_BINS)
fuzz: fuzz-build
	@tests/fuzz/run.sh $(FUZZ_SECONDS) $(FUZZ_TARGETS)
fuzz-check: fuzz-build
	@tests/fuzz/run.sh --check $(FUZZ_CHECK_SECONDS) $(FUZZ_TARGETS)

# ---- soak (not in make test; docs/faults.md "Soak") --------------------------------------------
# The two-process rig in real time for SOAK_SECONDS (tests/soak/run.sh), then SOAK_TICKS 1 ms ticks
# of the lockstep rig (build/bin/teleop-soak).
SOAK_SECONDS ?= 1800
SOAK_TICKS   ?= 10000000
SOAK_BINS := $(addprefix build/bin/,teleopd teleop-telemetry teleop-ctl teleop-keygen teleop-soak)
.PHONY: soak
soak: deps
	@$(MAKE) --no-print-directory $(if $(filter -j%,$(MAKEFLAGS)),,-j$(NPROC)) $(SOAK_BINS)
	@status=0; tests/soak/run.sh $(SOAK_SECONDS) || status=1; \
	 build/bin/teleop-soak --ticks $(SOAK_TICKS) || status=1; exit $$status

list:
	@echo "modules: $(LIB_MODULES)"; echo "programs: $(PROGS)"; echo "suites: $(SUITES)"; echo "fuzz targets: $(FUZZ_TARGETS)"

clean:
	rm -rf build
