/* startup.c: a Cortex-M4F start-up for QEMU's mps2-an386 board with semihosting (newlib's rdimon:
 * stdio and files through the debugger, here QEMU). Shipped by vdcgen (vdcgen/emit/targets.py) for
 * running the generated controller under emulation; on a real board use its vendor's start-up.
 *
 * The vector table holds the initial stack pointer and the reset handler; the reset handler
 * enables the FPU (CP10 and CP11 in CPACR), copies .data, clears .bss, opens the semihosting
 * handles and calls main(argc, argv) with VDCGEN_ARGV (a comma-separated list of string literals),
 * then exits through semihosting. */
#include <stdlib.h>

extern unsigned long __etext;           /* the linker script's symbols (an386.ld): .data's image, */
extern unsigned long __data_start__;    /* .data and .bss */
extern unsigned long __data_end__;
extern unsigned long __bss_start__;
extern unsigned long __bss_end__;
extern void __stack_top(void);     /* the linker script's address, declared as a function so that
                                      the vector table holds it without an object-to-function cast */
extern int main(int argc, char** argv);
extern void initialise_monitor_handles(void);
extern void (*const vectors[16])(void);
void reset_handler(void);
void fault_handler(void);
void _init(void);
void _fini(void);

#ifndef VDCGEN_ARGV
#define VDCGEN_ARGV "main"
#endif

void fault_handler(void) { exit(99); }     /* a hard fault, bus fault, ...: exit code 99 */
void _init(void) {}                        /* no constructors in C99 code */
void _fini(void) {}

__attribute__((section(".isr_vector"), used))
void (*const vectors[16])(void) = {
  __stack_top, reset_handler, fault_handler, fault_handler, fault_handler, fault_handler,
  fault_handler, NULL, NULL, NULL, NULL, fault_handler, fault_handler, NULL, fault_handler, fault_handler };

void reset_handler(void) {
  static char* argv[] = { VDCGEN_ARGV, NULL };   /* argv[argc] is a null pointer (C99 5.1.2.2.1) */
  volatile unsigned long* cpacr = (volatile unsigned long*)0xE000ED88UL;   /* the CPACR */
  const unsigned long* src = &__etext;
  unsigned long* dst = &__data_start__;
  int argc = 0;
  *cpacr |= (0xFUL << 20);
  __asm volatile ("dsb\n isb");
  while (dst < &__data_end__) {
    *dst = *src;
    ++dst;
    ++src;
  }
  dst = &__bss_start__;
  while (dst < &__bss_end__) {
    *dst = 0UL;
    ++dst;
  }
  while (argv[argc] != NULL) {         /* argv is in .data: counted once it is copied */
    ++argc;
  }
  initialise_monitor_handles();
  exit(main(argc, argv));
}
