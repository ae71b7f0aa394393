# Builds libserial_6dof.a and the example loop. Needs a C99 compiler and libm only.
CC ?= cc
CFLAGS ?= -O2 -std=c99 -Wall -Wextra -pedantic

all: example

libserial_6dof.a: serial_6dof.o
	ar rcs $@ $^

serial_6dof.o: serial_6dof.c serial_6dof.h
	$(CC) $(CFLAGS) -c serial_6dof.c -o $@

example: example_main.c libserial_6dof.a serial_6dof.h
	$(CC) $(CFLAGS) $(CPPFLAGS) example_main.c -L. -lserial_6dof -lm -o $@

run: example
	./example

clean:
	rm -f serial_6dof.o libserial_6dof.a example

.PHONY: all run clean
