# Builds libcrane_3dof.a and the example loop. Needs a C99 compiler and libm only.
# `make -j2` compiles its 3 translation units at once.
CC ?= cc
CFLAGS ?= -O2 -std=c99 -Wall -Wextra -pedantic

all: example

libcrane_3dof.a: crane_3dof.o crane_3dof_controller_step.o crane_3dof_diagnostics.o
	ar rcs $@ $^

crane_3dof.o: crane_3dof.c crane_3dof.h
	$(CC) $(CFLAGS) -c crane_3dof.c -o $@

crane_3dof_controller_step.o: crane_3dof_controller_step.c crane_3dof.h
	$(CC) $(CFLAGS) -c crane_3dof_controller_step.c -o $@

crane_3dof_diagnostics.o: crane_3dof_diagnostics.c crane_3dof.h
	$(CC) $(CFLAGS) -c crane_3dof_diagnostics.c -o $@

example: example_main.c libcrane_3dof.a crane_3dof.h
	$(CC) $(CFLAGS) $(CPPFLAGS) example_main.c -L. -lcrane_3dof -lm -o $@

run: example
	./example

clean:
	rm -f crane_3dof.o crane_3dof_controller_step.o crane_3dof_diagnostics.o libcrane_3dof.a example

.PHONY: all run clean
