// The heap on transparent huge pages.
//
// A first touch of a fresh 4 KiB page costs ~8.5 µs in the VMs this program is measured on
// (docs/performance.md#huge-pages), and a 7B training step touches gigabytes of fresh activation
// memory: ~10% of the step went to page faults. The motif binary links tcmalloc; this wraps its
// system allocator so that every range tcmalloc takes from the kernel is advised MADV_HUGEPAGE,
// and the kernel backs it with 2 MiB pages (one fault per 512 pages). Works when the kernel's
// transparent huge pages are `always` or `madvise` (the Debian default); `never` leaves 4 KiB
// pages.
//
// MOTIF_HUGE_PAGES=0 advises MADV_NOHUGEPAGE instead (4 KiB pages even under `always`), for
// measuring what the huge pages buy.
#pragma once

#include <string>

namespace motif::cli {

// Installs the wrapper; call once, first thing in main, before large allocations. A no-op in
// builds without tcmalloc (sanitizers).
void use_huge_page_heap();

// "transparent huge pages (kernel: madvise)", "4 KiB pages (MOTIF_HUGE_PAGES=0)", ...: what the
// heap runs on, for the bench report.
std::string heap_pages_description();

}  // namespace motif::cli
