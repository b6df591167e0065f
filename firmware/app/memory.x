/* QEMU mps2-an386 (Arm AN386, Cortex-M4F) memory map, as QEMU models it
 * (hw/arm/mps2.c, shared with AN385):
 *   0x00000000..0x003fffff  ZBT SSRAM1, 4 MiB  - code memory; `-kernel` loads
 *                                                the ELF here and the vector
 *                                                table at 0 is read at reset
 *   0x20000000..0x203fffff  ZBT SSRAM2&3, 4 MiB - data
 * Both are RAM in QEMU; we treat SSRAM1 as "flash" (it is what a real part's
 * flash would hold) and size the flash budget against it.
 */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
