# Builds libtimber_crane_4dof.a and the example loop. Needs a C99 compiler and libm only.
# `make -j2` compiles its 3 translation units at once.
CC ?= cc
CFLAGS ?= -O2 -std=c99 -Wall -Wextra -pedantic

all: example

libtimber_crane_4dof.a: timber_crane_4dof.o timber_crane_4dof_controller_step.o timber_crane_4dof_diagnostics.o
	ar rcs $@ $^

timber_crane_4dof.o: timber_crane_4dof.c timber_crane_4dof.h
	$(CC) $(CFLAGS) -c timber_crane_4dof.c -o $@

timber_crane_4dof_controller_step.o: timber_crane_4dof_controller_step.c timber_crane_4dof.h
	$(CC) $(CFLAGS) -c timber_crane_4dof_controller_step.c -o $@

timber_crane_4dof_diagnostics.o: timber_crane_4dof_diagnostics.c timber_crane_4dof.h
	$(CC) $(CFLAGS) -c timber_crane_4dof_diagnostics.c -o $@

example: example_main.c libtimber_crane_4dof.a timber_crane_4dof.h
	$(CC) $(CFLAGS) $(CPPFLAGS) example_main.c -L. -ltimber_crane_4dof -lm -o $@

run: example
	./example

clean:
	rm -f timber_crane_4dof.o timber_crane_4dof_controller_step.o timber_crane_4dof_diagnostics.o libtimber_crane_4dof.a example

.PHONY: all run clean
