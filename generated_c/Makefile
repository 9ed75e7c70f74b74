# generated — do not edit. Regenerate with: annsym generate
# (annsym 0.1.0 code generator, CasADi 3.8.2; see manifest.json)

# Host build of the generated C: one controller library per build directory and the
# closed-loop example linked against each. Plant and model code (host/) is double.
#   make                 build every example into $(OUT)/
#   make run-speed_double run the generation's scenario, CSV on stdout
ifeq ($(origin CC),default)
CC = gcc
endif
CFLAGS ?= -std=c99 -O2 -Wall -Wextra -pedantic
LDLIBS = -lm
OUT ?= build

BUILDS = speed_double speed_float size_double size_float
HOST_OBJS = $(OUT)/host/annsym_plant.o $(OUT)/host/annsym_plant_casadi.o

.PHONY: all clean run-speed_double run-speed_float run-size_double run-size_float
all: $(OUT)/annsym_example_speed_double $(OUT)/annsym_example_speed_float $(OUT)/annsym_example_size_double $(OUT)/annsym_example_size_float

$(OUT)/host/%.o: host/%.c host/annsym_plant.h host/annsym_plant_casadi.h
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -Ihost -c $< -o $@

$(OUT)/speed_double/%.o: speed_double/%.c speed_double/annsym.h speed_double/annsym_controller_casadi.h speed_double/annsym_kernels.h
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -Ispeed_double -c $< -o $@

$(OUT)/speed_double/annsym_example.o: host/annsym_example.c speed_double/annsym.h host/annsym_plant.h
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -Ispeed_double -Ihost -c $< -o $@

$(OUT)/annsym_example_speed_double: $(OUT)/speed_double/annsym_example.o $(OUT)/speed_double/annsym.o $(OUT)/speed_double/annsym_controller_casadi.o $(HOST_OBJS)
	$(CC) $(CFLAGS) -o $@ $^ $(LDLIBS)

run-speed_double: $(OUT)/annsym_example_speed_double
	./$(OUT)/annsym_example_speed_double

$(OUT)/speed_float/%.o: speed_float/%.c speed_float/annsym.h speed_float/annsym_controller_casadi.h speed_float/annsym_kernels.h
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -Ispeed_float -c $< -o $@

$(OUT)/speed_float/annsym_example.o: host/annsym_example.c speed_float/annsym.h host/annsym_plant.h
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -Ispeed_float -Ihost -c $< -o $@

$(OUT)/annsym_example_speed_float: $(OUT)/speed_float/annsym_example.o $(OUT)/speed_float/annsym.o $(OUT)/speed_float/annsym_controller_casadi.o $(HOST_OBJS)
	$(CC) $(CFLAGS) -o $@ $^ $(LDLIBS)

run-speed_float: $(OUT)/annsym_example_speed_float
	./$(OUT)/annsym_example_speed_float

$(OUT)/size_double/%.o: size_double/%.c size_double/annsym.h size_double/annsym_controller_casadi.h size_double/annsym_kernels.h
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -Isize_double -c $< -o $@

$(OUT)/size_double/annsym_example.o: host/annsym_example.c size_double/annsym.h host/annsym_plant.h
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -Isize_double -Ihost -c $< -o $@

$(OUT)/annsym_example_size_double: $(OUT)/size_double/annsym_example.o $(OUT)/size_double/annsym.o $(OUT)/size_double/annsym_controller_casadi.o $(HOST_OBJS)
	$(CC) $(CFLAGS) -o $@ $^ $(LDLIBS)

run-size_double: $(OUT)/annsym_example_size_double
	./$(OUT)/annsym_example_size_double

$(OUT)/size_float/%.o: size_float/%.c size_float/annsym.h size_float/annsym_controller_casadi.h size_float/annsym_kernels.h
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -Isize_float -c $< -o $@

$(OUT)/size_float/annsym_example.o: host/annsym_example.c size_float/annsym.h host/annsym_plant.h
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -Isize_float -Ihost -c $< -o $@

$(OUT)/annsym_example_size_float: $(OUT)/size_float/annsym_example.o $(OUT)/size_float/annsym.o $(OUT)/size_float/annsym_controller_casadi.o $(HOST_OBJS)
	$(CC) $(CFLAGS) -o $@ $^ $(LDLIBS)

run-size_float: $(OUT)/annsym_example_size_float
	./$(OUT)/annsym_example_size_float

clean:
	rm -rf $(OUT)
