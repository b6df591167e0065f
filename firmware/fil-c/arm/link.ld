/* QEMU netduinoplus2 (STM32F405, Cortex-M4F), as firmware/fil-fw/memory.x: flash at
 * 0x08000000 (aliased at 0, where the core reads its vectors), SRAM at 0x20000000 of which
 * the top 16 KiB of the 128 KiB are left out of RAM for the warm-start snapshot
 * (fil_retained at _fil_retained: no section covers it, so neither QEMU's reset nor the
 * start-up code touches it). */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 1M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 112K
}

ENTRY(reset_handler)
_stack_top = ORIGIN(RAM) + LENGTH(RAM);
_fil_retained = ORIGIN(RAM) + LENGTH(RAM);

SECTIONS
{
  .vector_table ORIGIN(FLASH) : { KEEP(*(.vector_table)) } > FLASH
  .text : { *(.text .text.*) } > FLASH
  .rodata : ALIGN(4) { *(.rodata .rodata.*) } > FLASH
  /* The measurement build's embedded session: its own section, left out of the flash figure. */
  .session : ALIGN(4) { KEEP(*(.session)) } > FLASH
  .data : ALIGN(4)
  {
    _sdata = .;
    *(.data .data.*)
    . = ALIGN(4);
    _edata = .;
  } > RAM AT > FLASH
  _sidata = LOADADDR(.data);
  .bss (NOLOAD) : ALIGN(8)
  {
    _sbss = .;
    *(.bss .bss.* COMMON)
    . = ALIGN(4);
    _ebss = .;
  } > RAM
  /DISCARD/ : { *(.ARM.exidx .ARM.exidx.* .ARM.extab.*) }
}
