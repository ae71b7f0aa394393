# Builds libhydraulic_2dof.a and the example loop. Needs a C99 compiler and libm only.
# `make -j2` compiles its 3 translation units at once.
CC ?= cc
CFLAGS ?= -O2 -std=c99 -Wall -Wextra -pedantic

all: example

libhydraulic_2dof.a: hydraulic_2dof.o hydraulic_2dof_controller_step.o hydraulic_2dof_diagnostics.o
	ar rcs $@ $^

hydraulic_2dof.o: hydraulic_2dof.c hydraulic_2dof.h
	$(CC) $(CFLAGS) -c hydraulic_2dof.c -o $@

hydraulic_2dof_controller_step.o: hydraulic_2dof_controller_step.c hydraulic_2dof.h
	$(CC) $(CFLAGS) -c hydraulic_2dof_controller_step.c -o $@

hydraulic_2dof_diagnostics.o: hydraulic_2dof_diagnostics.c hydraulic_2dof.h
	$(CC) $(CFLAGS) -c hydraulic_2dof_diagnostics.c -o $@

example: example_main.c libhydraulic_2dof.a hydraulic_2dof.h
	$(CC) $(CFLAGS) $(CPPFLAGS) example_main.c -L. -lhydraulic_2dof -lm -o $@

run: example
	./example

clean:
	rm -f hydraulic_2dof.o hydraulic_2dof_controller_step.o hydraulic_2dof_diagnostics.o libhydraulic_2dof.a example

.PHONY: all run clean
