# Builds libpanda.a and the example loop. Needs a C99 compiler and libm only.
# `make -j2` compiles its 3 translation units at once.
CC ?= cc
CFLAGS ?= -O2 -std=c99 -Wall -Wextra -pedantic

all: example

libpanda.a: panda.o panda_controller_step.o panda_diagnostics.o
	ar rcs $@ $^

panda.o: panda.c panda.h
	$(CC) $(CFLAGS) -c panda.c -o $@

panda_controller_step.o: panda_controller_step.c panda.h
	$(CC) $(CFLAGS) -c panda_controller_step.c -o $@

panda_diagnostics.o: panda_diagnostics.c panda.h
	$(CC) $(CFLAGS) -c panda_diagnostics.c -o $@

example: example_main.c libpanda.a panda.h
	$(CC) $(CFLAGS) $(CPPFLAGS) example_main.c -L. -lpanda -lm -o $@

run: example
	./example

clean:
	rm -f panda.o panda_controller_step.o panda_diagnostics.o libpanda.a example

.PHONY: all run clean
