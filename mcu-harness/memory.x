/* QEMU's mps2-an500 (Cortex-M7) and mps2-an386 (Cortex-M4) memory map (hw/arm/mps2.c):
 * 4 MiB ZBT SSRAM1 at 0x0 holds the image and stands in for flash, 4 MiB ZBT SSRAM2/3 at
 * 0x2000_0000 is the RAM. cortex-m-rt puts .data/.bss at the start of RAM and the stack at its
 * end, growing down: the N = 256 twin (548 KB in .bss) and Twin::new's by-value temporaries
 * (measured, printed as `target construct_stack_bytes`) both fit. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
