/* fmu_zip.c -- a store-only ZIP writer (the FMU is such an archive) and the
 * RUNPATH of the shared objects it carries. */
#include <elf.h>
#include <stdlib.h>
#include <string.h>

#include "fmu_internal.h"

uint32_t ht_crc32(const void* data, size_t len) {
  uint32_t table[256]; /* per call: no shared state between threads */
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = c & 1 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    table[i] = c;
  }
  const unsigned char* p = data;
  uint32_t c = 0xFFFFFFFFu;
  for (size_t i = 0; i < len; ++i) c = table[(c ^ p[i]) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

typedef struct zip_entry {
  char* name;
  uint32_t crc, size, offset;
} zip_entry;

struct ht_zip {
  FILE* f;
  zip_entry* e;
  int n, cap;
  uint32_t off;
  int bad;
};

static void put16(unsigned char* p, unsigned v) { p[0] = v & 0xFF, p[1] = (v >> 8) & 0xFF; }
static void put32(unsigned char* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = (v >> (8 * i)) & 0xFF;
}

ht_zip* ht_zip_open(FILE* f) {
  ht_zip* z = calloc(1, sizeof *z);
  if (z) z->f = f;
  return z;
}

static int zwrite(ht_zip* z, const void* p, size_t n) {
  if (n && fwrite(p, 1, n, z->f) != n) z->bad = 1;
  z->off += (uint32_t)n;
  return z->bad ? HT_EFILE : HT_OK;
}

/* DOS time of 1980-01-01 00:00: the archive does not depend on the clock */
#define ZIP_DOS_DATE 0x0021
#define ZIP_DOS_TIME 0x0000

int ht_zip_add(ht_zip* z, const char* name, const void* data, size_t len) {
  if (len > 0xFFFFFFF0u || z->off > 0xFFFFFFF0u - len) return HT_EINVAL; /* no ZIP64 */
  if (z->n == z->cap) {
    const int cap = z->cap ? 2 * z->cap : 16;
    zip_entry* e = realloc(z->e, sizeof *e * (size_t)cap);
    if (!e) return HT_ENOMEM;
    z->e = e, z->cap = cap;
  }
  const size_t nl = strlen(name);
  zip_entry* e = &z->e[z->n];
  e->name = malloc(nl + 1);
  if (!e->name) return HT_ENOMEM;
  memcpy(e->name, name, nl + 1);
  e->crc = ht_crc32(data, len);
  e->size = (uint32_t)len;
  e->offset = z->off;
  z->n++;
  unsigned char h[30];
  put32(h, 0x04034b50u);
  put16(h + 4, 20);    /* version needed: 2.0 */
  put16(h + 6, 0);     /* flags */
  put16(h + 8, 0);     /* stored */
  put16(h + 10, ZIP_DOS_TIME);
  put16(h + 12, ZIP_DOS_DATE);
  put32(h + 14, e->crc);
  put32(h + 18, e->size);
  put32(h + 22, e->size);
  put16(h + 26, (unsigned)nl);
  put16(h + 28, 0);
  zwrite(z, h, sizeof h);
  zwrite(z, name, nl);
  return zwrite(z, data, len);
}

int ht_zip_close(ht_zip* z) {
  if (!z) return HT_EINVAL;
  const uint32_t cd = z->off;
  for (int i = 0; i < z->n; ++i) {
    const zip_entry* e = &z->e[i];
    unsigned char h[46];
    put32(h, 0x02014b50u);
    put16(h + 4, (3u << 8) | 20); /* made by: Unix, 2.0 */
    put16(h + 6, 20);
    put16(h + 8, 0);
    put16(h + 10, 0);
    put16(h + 12, ZIP_DOS_TIME);
    put16(h + 14, ZIP_DOS_DATE);
    put32(h + 16, e->crc);
    put32(h + 20, e->size);
    put32(h + 24, e->size);
    put16(h + 28, (unsigned)strlen(e->name));
    put16(h + 30, 0);
    put16(h + 32, 0);
    put16(h + 34, 0);
    put16(h + 36, 0);
    put32(h + 38, (0100644u) << 16); /* regular file, rw-r--r-- */
    put32(h + 42, e->offset);
    zwrite(z, h, sizeof h);
    zwrite(z, e->name, strlen(e->name));
  }
  unsigned char end[22];
  put32(end, 0x06054b50u);
  put16(end + 4, 0);
  put16(end + 6, 0);
  put16(end + 8, (unsigned)z->n);
  put16(end + 10, (unsigned)z->n);
  put32(end + 12, z->off - cd);
  put32(end + 16, cd);
  put16(end + 20, 0);
  zwrite(z, end, sizeof end);
  const int rc = z->bad ? HT_EFILE : HT_OK;
  for (int i = 0; i < z->n; ++i) free(z->e[i].name);
  free(z->e);
  free(z);
  return rc;
}

/* The file offset of virtual address va (through the PT_LOAD segments). */
static int va_offset(const unsigned char* elf, size_t len, const Elf64_Ehdr* eh, uint64_t va,
                     uint64_t* off) {
  for (int i = 0; i < eh->e_phnum; ++i) {
    Elf64_Phdr ph;
    const size_t at = eh->e_phoff + (size_t)i * eh->e_phentsize;
    if (at + sizeof ph > len) return HT_EINVAL;
    memcpy(&ph, elf + at, sizeof ph);
    if (ph.p_type == PT_LOAD && va >= ph.p_vaddr && va < ph.p_vaddr + ph.p_filesz) {
      *off = ph.p_offset + (va - ph.p_vaddr);
      return *off < len ? HT_OK : HT_EINVAL;
    }
  }
  return HT_EINVAL;
}

int ht_elf_set_origin_runpath(unsigned char* elf, size_t len) {
  Elf64_Ehdr eh;
  if (len < sizeof eh) return HT_EINVAL;
  memcpy(&eh, elf, sizeof eh);
  if (memcmp(eh.e_ident, ELFMAG, SELFMAG) != 0 || eh.e_ident[EI_CLASS] != ELFCLASS64 ||
      eh.e_phentsize != sizeof(Elf64_Phdr))
    return HT_EINVAL;
  uint64_t dyn_off = 0, dyn_size = 0;
  for (int i = 0; i < eh.e_phnum; ++i) {
    Elf64_Phdr ph;
    const size_t at = eh.e_phoff + (size_t)i * eh.e_phentsize;
    if (at + sizeof ph > len) return HT_EINVAL;
    memcpy(&ph, elf + at, sizeof ph);
    if (ph.p_type == PT_DYNAMIC) dyn_off = ph.p_offset, dyn_size = ph.p_filesz;
  }
  if (!dyn_size || dyn_off + dyn_size > len) return HT_EINVAL;
  uint64_t strtab = 0, path[2] = {0, 0};
  int have[2] = {0, 0};
  for (uint64_t o = dyn_off; o + sizeof(Elf64_Dyn) <= dyn_off + dyn_size; o += sizeof(Elf64_Dyn)) {
    Elf64_Dyn d;
    memcpy(&d, elf + o, sizeof d);
    if (d.d_tag == DT_NULL) break;
    if (d.d_tag == DT_STRTAB) strtab = d.d_un.d_ptr;
    if (d.d_tag == DT_RUNPATH) path[0] = d.d_un.d_val, have[0] = 1;
    if (d.d_tag == DT_RPATH) path[1] = d.d_un.d_val, have[1] = 1;
  }
  if (!have[0] && !have[1]) return HT_EINVAL; /* nothing to point at $ORIGIN */
  uint64_t str_off;
  if (va_offset(elf, len, &eh, strtab, &str_off) != HT_OK) return HT_EINVAL;
  for (int k = 0; k < 2; ++k) {
    if (!have[k]) continue;
    const uint64_t at = str_off + path[k];
    if (at >= len) return HT_EINVAL;
    const size_t old = strnlen((const char*)elf + at, len - at);
    static const char origin[] = "$ORIGIN";
    if (old < sizeof origin - 1) return HT_EINVAL; /* no room: not ours to grow */
    memcpy(elf + at, origin, sizeof origin - 1);
    memset(elf + at + sizeof origin - 1, 0, old - (sizeof origin - 1));
  }
  return HT_OK;
}
