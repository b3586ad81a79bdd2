# Benchmark tools (tests/bench/*.c with their own main()).
BENCH_TOOLS := $(B)/bench/exr_average

$(B)/bench/%: tests/bench/%.c $(B)/libpmproto.a $(B)/libpmcore.a
	@mkdir -p $(dir $@)
	$(CC) $(ALL_CFLAGS) -o $@ $< $(B)/libpmproto.a $(B)/libpmcore.a $(LIBS)

all: $(BENCH_TOOLS)
