/*
 * malloc.c - malloc and free of the WebAssembly modules (linked with
 * -sMALLOC=none instead of emmalloc; docs/WASM.md): Kernighan and
 * Ritchie's allocator, a circular free list in address order, next fit,
 * blocks split on allocation and merged with their free neighbours when
 * freed, the heap grown at its end as emscripten's sbrk grows it. The
 * modules are 1.4 KB smaller than with emmalloc (0.7 KB gzipped), as fast,
 * and their heap about as large (docs/WASM.md). The decoder calls only
 * malloc and free (c/common/common.c), and so does the loader.
 */
#include <emscripten/heap.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

/* a block's header, 8 bytes, so that the payload stays 8-byte aligned:
 * the next free block (free blocks only) and the size in headers */
typedef struct header {
    struct header *next;
    uint32_t size;
} header;

#define MAX_REQUEST ((size_t)1 << 30) /* its size in headers fits, and so does the heap's end */
#define GROW_MIN 8192u                /* headers (64 KB): the heap grows by at least this */

extern unsigned char __heap_base; /* where the heap starts (wasm-ld), 16-byte aligned */
static uintptr_t heap_end;        /* the first byte no block holds */
static header base;               /* the list's entry, of size 0 */
static header *freep;             /* where the next search starts */

void *malloc(size_t n)
{
    header *p, *prev;
    uint32_t units;
    if (n > MAX_REQUEST)
        return NULL;
    units = (uint32_t)((n + sizeof(header) - 1) / sizeof(header)) + 1;
    if (!freep) {
        base.next = freep = &base;
        heap_end = (uintptr_t)&__heap_base;
    }
    for (prev = freep, p = prev->next;; prev = p, p = p->next) {
        if (p->size >= units) {
            if (p->size == units)
                prev->next = p->next;
            else { /* the block's end is taken */
                p->size -= units;
                p += p->size;
                p->size = units;
            }
            freep = prev;
            return p + 1;
        }
        if (p == freep) { /* round the list once: the heap grows */
            uint32_t grow = units > GROW_MIN ? units : GROW_MIN;
            uintptr_t end = heap_end + (uintptr_t)grow * sizeof(header);
            if (end < heap_end ||
                (end > __builtin_wasm_memory_size(0) * (uintptr_t)65536 && !emscripten_resize_heap(end)))
                return NULL;
            p = (header *)heap_end;
            heap_end = end;
            p->size = grow;
            free(p + 1); /* into the list, merged with the free block before it */
            p = freep;
        }
    }
}

void free(void *ap)
{
    header *b, *p;
    if (!ap)
        return;
    b = (header *)ap - 1;
    for (p = freep; !(b > p && b < p->next); p = p->next)
        if (p >= p->next && (b > p || b < p->next))
            break; /* b at either end of the list */
    if (b + b->size == p->next) { /* merged with the block after it */
        b->size += p->next->size;
        b->next = p->next->next;
    } else
        b->next = p->next;
    if (p + p->size == b) { /* and with the one before */
        p->size += b->size;
        p->next = b->next;
    } else
        p->next = b;
    freep = p;
}
