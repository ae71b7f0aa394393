# Builds libserial_6dof.a and the example loop. Needs a C99 compiler and libm only.
# `make -j2` compiles its 3 translation units at once.
CC ?= cc
CFLAGS ?= -O2 -std=c99 -Wall -Wextra -pedantic

all: example

libserial_6dof.a: serial_6dof.o serial_6dof_controller_step.o serial_6dof_diagnostics.o
	ar rcs $@ $^

serial_6dof.o: serial_6dof.c serial_6dof.h
	$(CC) $(CFLAGS) -c serial_6dof.c -o $@

serial_6dof_controller_step.o: serial_6dof_controller_step.c serial_6dof.h
	$(CC) $(CFLAGS) -c serial_6dof_controller_step.c -o $@

serial_6dof_diagnostics.o: serial_6dof_diagnostics.c serial_6dof.h
	$(CC) $(CFLAGS) -c serial_6dof_diagnostics.c -o $@

example: example_main.c libserial_6dof.a serial_6dof.h
	$(CC) $(CFLAGS) $(CPPFLAGS) example_main.c -L. -lserial_6dof -lm -o $@

run: example
	./example

clean:
	rm -f serial_6dof.o serial_6dof_controller_step.o serial_6dof_diagnostics.o libserial_6dof.a example

.PHONY: all run clean
