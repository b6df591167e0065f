/* QEMU netduinoplus2 (STM32F405RG, Cortex-M4F at 168 MHz), as QEMU models it
 * (hw/arm/stm32f405_soc.c):
 *   0x08000000..0x080fffff  flash, 1 MiB (aliased at 0, where the core reads its vectors)
 *   0x20000000..0x2002ffff  SRAM, 192 KiB as QEMU maps it (the part has 128 KiB of SRAM
 *                           and 64 KiB of CCM data RAM; this program needs under 16 KiB)
 * The top 16 KiB of SRAM are left out of RAM: the warm-start snapshot lives there, at an
 * address no section of the ELF covers, so neither a reset (QEMU reloads the ELF's
 * segments and zeroes their .bss parts) nor the start-up code touches it. On a real
 * STM32F405 the same holds for any SRAM that the start-up code leaves alone (a warm reset
 * keeps SRAM; a power cycle does not, and then the CRC fails and the boot is cold).
 */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 1M
  RAM   : ORIGIN = 0x20000000, LENGTH = 112K
}
_fil_retained = ORIGIN(RAM) + LENGTH(RAM);
