# A Make-based downstream build (as firmware projects use): the include flags come only from
# `pkg-config --cflags aeromanip`, so the program compiles against the installed tree that
# PKG_CONFIG_PATH points to. Run from an output directory:
#   make -f <this file> SRCDIR=<tests/packaging> [CXX=...]
SRCDIR ?= ..
CXX ?= c++
PKG_CONFIG ?= pkg-config
AEROMANIP_CFLAGS := $(shell $(PKG_CONFIG) --cflags aeromanip)

consumer: $(SRCDIR)/consumer.cpp
	@test -n "$(AEROMANIP_CFLAGS)" || { echo "pkg-config found no aeromanip"; exit 1; }
	$(CXX) -std=c++17 -O2 $(AEROMANIP_CFLAGS) $< -o $@

.PHONY: check
check: consumer
	./consumer
