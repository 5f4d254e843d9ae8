# teleop firmware: one non-recursive Makefile.
#
# Conventions (nothing below needs editing when a file is added):
#   library module  every directory (rt/ drivers/ control/ ipc/ tools/common/ tests/support/) that holds .cpp
#                   files and no main.cpp; its .cpp files become build/<variant>/lib/<module>.a
#   program         every directory under rt/ tools/ that holds main.cpp; all .cpp files in it become
#                   build/bin/<dirname> (sanitizer variants: build/<variant>/bin/<dirname>)
#   test suite      tests/**/test_*.cpp, one CMocka binary each: build/tests/<name>
#                   suites named test_*_mt.cpp are concurrency suites and also run under TSan
#   link deps       a program or suite links the modules named in deps.<its dir> (table below),
#                   default: every library module. Archives link as one group: order is free.
#
# Variants: default (-O2), asan (ASan+UBSan), tsan (TSan). `make test` runs all three.

.DEFAULT_GOAL := all
SHELL := /bin/bash

CXX      ?= g++
CXXSTD   := -std=c++20
WARN     := -Wall -Wextra -Werror -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Wcast-align \
            -Wunused -Woverloaded-virtual -Wnull-dereference -Wformat=2
CPPFLAGS := -I. -isystem /usr/include/eigen3 -DTOML_HEADER_ONLY=0 -DTOML_SHARED_LIB=1 -MMD -MP
LDLIBS   := -lcmocka -lusb-1.0 -lsodium -ltomlplusplus -lpthread -lrt -ldl

FLAGS.default := -O2 -g
FLAGS.asan    := -O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all
FLAGS.tsan    := -O1 -g -fno-omit-frame-pointer -fsanitize=thread
VARIANTS      := default asan tsan

# ---- link dependencies (module paths, users before what they use) ----------------------------
deps.rt                  :=
deps.ipc                 := rt
deps.control             :=
deps.drivers/can         := rt
deps.drivers/barrett     := drivers/can rt
deps.drivers/hand_emu    := drivers/barrett drivers/can rt
deps.drivers/usb         := rt
deps.drivers/falcon      := drivers/usb rt
deps.drivers/falcon_emu  := drivers/falcon drivers/usb rt
deps.ipc/link            := rt
deps.rt/config           := control rt
deps.tests/support       :=
deps.tools/teleop-latency := rt
deps.tools/teleop-plot    :=
deps.tools/teleop-demo    := tools/common rt/config control drivers/hand_emu ipc/link ipc rt
deps.tools/bench-latency := rt
deps.tools/bench-can     := drivers/hand_emu drivers/barrett drivers/can rt
deps.tools/teleop-hand-emu := drivers/hand_emu drivers/barrett drivers/can rt
build/tests/test_rt_latency_format build/asan/tests/test_rt_latency_format: | build/bin/teleop-latency
build/tests/test_sys_teleopd build/asan/tests/test_sys_teleopd: | build/bin/teleopd build/bin/udp-relay
deps.tools/bench-ring    :=
deps.tools/teleop-telemetry := ipc
build/tests/test_ipc_telemetry_tool build/asan/tests/test_ipc_telemetry_tool: | build/bin/teleop-telemetry
deps.tools/udp-relay     := ipc/link rt
deps.tools/teleop-keygen := ipc/link rt
# suites: a test directory links its own module and that module's deps, plus tests/support
deps.tests/rt            := tests/support rt
deps.tests/ipc           := tests/support ipc
deps.tests/control       := tests/support control
deps.tests/drivers/can   := tests/support drivers/can rt
deps.tests/drivers/barrett := tests/support drivers/hand_emu drivers/barrett drivers/can rt
deps.tests/rt-tier       := tests/support drivers/hand_emu drivers/barrett drivers/can rt
deps.tests/drivers/falcon  := tests/support drivers/falcon_emu drivers/falcon drivers/usb rt
deps.tests/ipc/link      := tests/support ipc/link ipc rt
deps.tests/rt/config     := tests/support rt/config control rt

# ---- discovery --------------------------------------------------------------------------------
SRC_ROOTS   := rt drivers control ipc tools tests
ALL_CPP     := $(shell find $(SRC_ROOTS) -name '*.cpp' 2>/dev/null | sort)
MAIN_CPP    := $(filter %/main.cpp,$(ALL_CPP))
PROG_DIRS   := $(patsubst %/,%,$(dir $(MAIN_CPP)))
TEST_CPP    := $(shell find tests -name 'test_*.cpp' 2>/dev/null | sort)
LIB_CPP     := $(filter-out $(TEST_CPP) $(addsuffix /%,$(PROG_DIRS)),$(ALL_CPP))
LIB_MODULES := $(sort $(patsubst %/,%,$(dir $(LIB_CPP))))
PROGS       := $(notdir $(PROG_DIRS))
SUITES      := $(basename $(notdir $(TEST_CPP)))
MT_SUITES   := $(filter %_mt,$(SUITES))

# deps of a directory: its table entry, else every module; only modules that exist are linked
link_mods = $(filter $(LIB_MODULES),$(if $(filter undefined,$(origin deps.$(1))),$(LIB_MODULES),$(deps.$(1))))
suite_dir = $(patsubst %/,%,$(dir $(filter %/$(1).cpp,$(TEST_CPP))))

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
	@$$(CXX) $$(FLAGS.$(1)) -o $$@ $$(filter %.o,$$^) -Wl,--start-group $$(filter %.a,$$^) -Wl,--end-group $$(LDLIBS)
endef

# $(1) variant, $(2) output root, $(3) suite name
define suite_rule
$(2)/tests/$(3): $(2)/obj/$(call suite_dir,$(3))/$(3).o \
                 $(foreach m,$(call link_mods,$(call suite_dir,$(3))),$(2)/lib/$(m).a)
	@mkdir -p $$(@D)
	@echo "  LD  [$(1)] $$@"
	@$$(CXX) $$(FLAGS.$(1)) -o $$@ $$(filter %.o,$$^) -Wl,--start-group $$(filter %.a,$$^) -Wl,--end-group $$(LDLIBS)
endef

root.default := build
root.asan    := build/asan
root.tsan    := build/tsan
bin.default  := build/bin
bin.asan     := build/asan/bin
bin.tsan     := build/tsan/bin

$(foreach v,$(VARIANTS),$(eval $(call variant_rules,$(v),$(root.$(v)))))
$(foreach v,$(VARIANTS),$(foreach m,$(LIB_MODULES),\
  $(eval $(root.$(v))/lib/$(m).a: $(patsubst %.cpp,$(root.$(v))/obj/%.o,$(call own_cpp,$(m))))))
$(foreach v,$(VARIANTS),$(foreach p,$(PROG_DIRS),$(eval $(call prog_rule,$(v),$(root.$(v)),$(bin.$(v)),$(p)))))
$(foreach v,$(VARIANTS),$(foreach s,$(SUITES),$(eval $(call suite_rule,$(v),$(root.$(v)),$(s)))))

BINS        := $(addprefix build/bin/,$(PROGS))
TESTS       := $(addprefix build/tests/,$(SUITES))
ASAN_TESTS  := $(addprefix build/asan/tests/,$(SUITES))
TSAN_TESTS  := $(addprefix build/tsan/tests/,$(MT_SUITES))

-include $(shell find build -name '*.d' 2>/dev/null)

# ---- goals ------------------------------------------------------------------------------------
.PHONY: all deps test test-default test-asan test-tsan bench latency demo clean install list suite

all: $(BINS) $(TESTS)

deps:
	@tools/deps.sh

# Suites are run by one script that prints each suite's CMocka result and a final tally line.
test: deps
	@$(MAKE) --no-print-directory all
	@$(MAKE) --no-print-directory $(ASAN_TESTS) $(TSAN_TESTS)
	@tests/run-suites.sh build/tests:default build/asan/tests:asan build/tsan/tests:tsan
	@$(MAKE) --no-print-directory test-rt

# The real-kernel tier: PREEMPT_RT, SocketCAN on vcan, netem, under qemu (docs/rt-tier.md).
.PHONY: test-rt
RT_BINS := $(addprefix build/bin/,teleopd teleop-hand-emu teleop-telemetry teleop-keygen teleop-latency) build/tests/test_rt_vcan
test-rt: deps $(RT_BINS)
	@tools/rt-tier/run.sh

test-default: $(TESTS)
	@tests/run-suites.sh build/tests:default

test-asan: $(ASAN_TESTS)
	@tests/run-suites.sh build/asan/tests:asan

test-tsan: $(TSAN_TESTS)
	@tests/run-suites.sh build/tsan/tests:tsan

# one suite in every variant it has: make suite S=test_spsc_ring_mt
suite: build/tests/$(S) build/asan/tests/$(S) $(if $(filter %_mt,$(S)),build/tsan/tests/$(S))
	@for b in $^; do echo "== $$b"; $$b || exit 1; done

BENCHES := $(filter build/bin/bench-%,$(BINS))
bench: deps $(BENCHES)
	@for b in $(BENCHES); do echo "== $$b"; $$b || exit 1; done

latency: deps build/bin/teleop-latency
	build/bin/teleop-latency -D 10 -m -q

# The simulated rig: slave and master teleopd over UDP on 127.0.0.1 (tools/teleop-demo/main.cpp).
DEMO_BINS := build/bin/teleopd build/bin/teleop-telemetry build/bin/teleop-plot build/bin/teleop-demo
demo: deps
	@$(MAKE) --no-print-directory $(DEMO_BINS)
	@build/bin/teleop-demo

# Install for the rig (docs/deploy.md): PREFIX for programs and docs, DESTDIR for staging.
PREFIX  ?= /usr/local
DESTDIR ?=
INSTALL_BINS := teleopd teleop-telemetry teleop-keygen teleop-latency teleop-plot
install: $(addprefix build/bin/,$(INSTALL_BINS))
	install -d $(DESTDIR)$(PREFIX)/bin $(DESTDIR)$(PREFIX)/sbin $(DESTDIR)$(PREFIX)/share/doc/teleop \
	           $(DESTDIR)/etc/systemd/system $(DESTDIR)/etc/udev/rules.d $(DESTDIR)/usr/lib/tmpfiles.d $(DESTDIR)/etc/teleop
	install -m 0755 $(addprefix build/bin/,$(INSTALL_BINS)) $(DESTDIR)$(PREFIX)/bin/
	install -m 0755 tools/deploy/teleop-can-setup $(DESTDIR)$(PREFIX)/sbin/
	for u in teleopd-master.service teleopd-slave.service teleop-can@.service; do \
	  sed 's|/usr/local|$(PREFIX)|g' tools/deploy/$$u > $(DESTDIR)/etc/systemd/system/$$u && \
	  chmod 0644 $(DESTDIR)/etc/systemd/system/$$u; done
	install -m 0644 tools/deploy/99-novint-falcon.rules $(DESTDIR)/etc/udev/rules.d/
	install -m 0644 tools/deploy/teleop.conf.tmpfiles $(DESTDIR)/usr/lib/tmpfiles.d/teleop.conf
	for c in master.toml slave.toml; do [ -e $(DESTDIR)/etc/teleop/$$c ] || install -m 0640 tools/deploy/$$c $(DESTDIR)/etc/teleop/; done
	install -m 0644 docs/*.md $(DESTDIR)$(PREFIX)/share/doc/teleop/

list:
	@echo "modules: $(LIB_MODULES)"; echo "programs: $(PROGS)"; echo "suites: $(SUITES)"

clean:
	rm -rf build
