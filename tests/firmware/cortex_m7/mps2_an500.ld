/* Memory map of QEMU's mps2-an500 (ARM MPS2 + AN500 FPGA image, Cortex-M7), as QEMU 7.2 models
   it (`info mtree`): ZBT SSRAM1, 4 MiB at 0x00000000, holds the code and constants (the board's
   "flash"; QEMU loads the ELF there); ZBT SSRAM2/3, 4 MiB at 0x20000000, holds data, bss and the
   stack. The stack is a fixed region after .bss; the harness paints it at reset and reports its
   high-water mark. */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

STACK_SIZE = 0x8000; /* 32 KiB */

ENTRY(Reset_Handler)

SECTIONS
{
  .isr_vector : { KEEP(*(.isr_vector)) } > FLASH
  .text : { *(.text .text.*) *(.glue_7 .glue_7t .vfp11_veneer .v4_bx) } > FLASH
  .rodata : { . = ALIGN(4); *(.rodata .rodata.*) . = ALIGN(4); } > FLASH
  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  .ARM.exidx : { __exidx_start = .; *(.ARM.exidx* .gnu.linkonce.armexidx.*) __exidx_end = .; } > FLASH
  .init_array : {
    . = ALIGN(4);
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > FLASH
  __data_load = LOADADDR(.data);
  .data : ALIGN(8) { __data_start = .; *(.data .data.*) . = ALIGN(8); __data_end = .; } > RAM AT> FLASH
  .bss (NOLOAD) : ALIGN(8) { __bss_start = .; *(.bss .bss.*) *(COMMON) . = ALIGN(8); __bss_end = .; } > RAM
  .stack (NOLOAD) : ALIGN(8) { __stack_bottom = .; . += STACK_SIZE; __stack_top = .; } > RAM
}
