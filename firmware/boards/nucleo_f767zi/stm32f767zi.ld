/* STM32F767ZI: 2 MB flash at 0x08000000 (AXIM), RAM at 0x20000000: DTCM 128 KB, then SRAM1 368 KB
   and SRAM2 16 KB (RM0410 memory map). Everything the firmware uses lives in DTCM: data, bss,
   the DMA buffer (.dma) and the stack (top of DTCM). DTCM is not served by the D-cache, so the
   DMA reads what the CPU wrote without cache maintenance; the ASSERTs keep it so. SRAM1/2 are
   unused (cached, where a DMA buffer would need clean operations). No heap. */
ENTRY(Reset_Handler)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 2048K
  DTCM  (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
  SRAM  (rwx) : ORIGIN = 0x20020000, LENGTH = 384K
}

_estack = ORIGIN(DTCM) + LENGTH(DTCM);
_min_stack = 0x2000; /* 8 KB reserved for the main stack (worst case reported by -fstack-usage) */

SECTIONS
{
  .isr_vector : { KEEP(*(.isr_vector)) } > FLASH

  .text :
  {
    *(.text*)
    *(.rodata*)
    . = ALIGN(4);
  } > FLASH

  .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH

  .init_array :
  {
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > FLASH

  _sidata = LOADADDR(.data);
  .data :
  {
    . = ALIGN(4);
    _sdata = .;
    *(.data*)
    . = ALIGN(4);
    _edata = .;
  } > DTCM AT > FLASH

  .bss (NOLOAD) :
  {
    . = ALIGN(4);
    _sbss = .;
    *(.bss*)
    *(COMMON)
    . = ALIGN(4);
    _ebss = .;
  } > DTCM

  /* Source buffer of the radio TX DMA (main.cpp g_dma_buf): zero-initialised like .bss is not
     needed (the DMA sends only what was written). */
  .dma (NOLOAD) :
  {
    . = ALIGN(4);
    _sdma = .;
    KEEP(*(.dma*))
    . = ALIGN(4);
    _edma = .;
  } > DTCM

  /* Fault record kept across resets (fault_record.cpp): neither loaded nor zeroed. */
  .noinit (NOLOAD) :
  {
    . = ALIGN(4);
    *(.noinit*)
    . = ALIGN(4);
    _enoinit = .;
  } > DTCM

  ASSERT(_sdma >= ORIGIN(DTCM) && _edma <= ORIGIN(DTCM) + LENGTH(DTCM),
         "the DMA buffer must be in DTCM (not D-cached)")
  ASSERT(_edma > _sdma, "no DMA buffer in .dma")
  ASSERT(_enoinit + _min_stack <= _estack, "DTCM overflow: no room for the stack")

  /* Build attributes (CPU, FPU, ABI) stay in the ELF for tools that check them (readelf -A). */
  .ARM.attributes 0 : { KEEP(*(.ARM.attributes)) }
}
