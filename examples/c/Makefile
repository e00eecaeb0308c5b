# The S1 loop in C on the dtfel static library.
#
#   make LIB=path/to/libdtfel_ffi.a            (the no_std library: LDLIBS = -lm)
#   make LIB=... LDLIBS="-lm -lpthread -ldl"   (a library built with the default `std` feature)
#
# The no_std library: cargo build -p dtfel-ffi --no-default-features --profile ffi
# gives target/ffi/libdtfel_ffi.a.
CC ?= cc
# No contraction into fused multiply-adds: the C side's plant then rounds as Rust's does.
CFLAGS ?= -O2 -std=c11 -Wall -Wextra -ffp-contract=off
LIB ?= ../../target/ffi/libdtfel_ffi.a
LDLIBS ?= -lm
# Drop the library's unused sections (most of core's formatting, reachable only from panics).
LDFLAGS ?= -Wl,--gc-sections
OUT ?= .

$(OUT)/s1: s1.c ../../include/dtfel.h $(LIB)
	$(CC) $(CFLAGS) -D_DEFAULT_SOURCE -I../../include -o $@ s1.c $(LIB) $(LDFLAGS) $(LDLIBS)

clean:
	rm -f $(OUT)/s1

.PHONY: clean
