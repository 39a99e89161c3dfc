/* STM32H743 (RM0433 section 2.3.2, memory map).
 *
 * FLASH: the two 1 MiB banks at 0x08000000 (AXI, with the ART accelerator
 *        and the Cortex-M7 caches in front): code and the gain tables.
 * RAM:   DTCM, 128 KiB at 0x20000000: zero wait state, on the M7's own
 *        TCM port, never cached and not on the AXI/AHB bus matrix. The stack,
 *        .data and .bss go here: the tick's working set (q, v, tau, the
 *        x vector and the stack frames, well under 16 KiB) is read at core
 *        speed with no cache misses and no cache maintenance. DTCM is not
 *        reachable by DMA1/DMA2/BDMA (only MDMA), so board drivers that DMA
 *        sensor data must put their buffers in AXISRAM or SRAM1..3 (below)
 *        with #[link_section].
 */
MEMORY
{
  FLASH   : ORIGIN = 0x08000000, LENGTH = 2M
  RAM     : ORIGIN = 0x20000000, LENGTH = 128K
  /* Not used by this firmware; declared for the user's DMA buffers. */
  AXISRAM : ORIGIN = 0x24000000, LENGTH = 512K
  SRAM1   : ORIGIN = 0x30000000, LENGTH = 128K
  SRAM2   : ORIGIN = 0x30020000, LENGTH = 128K
  SRAM3   : ORIGIN = 0x30040000, LENGTH = 32K
  SRAM4   : ORIGIN = 0x38000000, LENGTH = 64K
}
