/* mhd.c -- the libmicrohttpd functions of the bench console (plugin/view),
 * as stubs that open libmicrohttpd when a console starts (plugin/base/dl.c):
 * linked, it and GnuTLS's chain were loaded by every start of the program.
 * Compiled into plugin/view's objects; a function the console starts to call
 * needs its stub here (the link fails without). */
#include <stdarg.h>
#include <stdint.h>
#include <sys/socket.h>

#include <microhttpd.h>

#include "ht_dl_call.h"

static ht_dl_lib g_mhd = {.soname = HT_MHD_SONAME, .feature = "the bench console (--view)"};

/* through its va_list form, which the variadic one calls too */
struct MHD_Daemon* MHD_start_daemon(unsigned int flags, uint16_t port, MHD_AcceptPolicyCallback apc, void* apc_cls,
                                    MHD_AccessHandlerCallback dh, void* dh_cls, ...) {
  __typeof__(&MHD_start_daemon_va) f;
  void* p = ht_dl_sym(&g_mhd, "MHD_start_daemon_va");
  if (!p) return NULL;
  *(void**)&f = p;
  va_list ap;
  va_start(ap, dh_cls);
  struct MHD_Daemon* d = f(flags, port, apc, apc_cls, dh, dh_cls, ap);
  va_end(ap);
  return d;
}
void MHD_stop_daemon(struct MHD_Daemon* daemon) { HT_DL_CALL_VOID(g_mhd, MHD_stop_daemon, daemon); }
/* the console asks for the client's address only, a kind that takes no
 * further arguments */
const union MHD_ConnectionInfo* MHD_get_connection_info(struct MHD_Connection* connection,
                                                        enum MHD_ConnectionInfoType info_type, ...) {
  HT_DL_CALL(g_mhd, MHD_get_connection_info, NULL, connection, info_type);
}
const char* MHD_lookup_connection_value(struct MHD_Connection* connection, enum MHD_ValueKind kind,
                                        const char* key) {
  HT_DL_CALL(g_mhd, MHD_lookup_connection_value, NULL, connection, kind, key);
}
enum MHD_Result MHD_queue_response(struct MHD_Connection* connection, unsigned int status_code,
                                   struct MHD_Response* response) {
  HT_DL_CALL(g_mhd, MHD_queue_response, MHD_NO, connection, status_code, response);
}
struct MHD_Response* MHD_create_response_from_callback(uint64_t size, size_t block_size,
                                                       MHD_ContentReaderCallback crc, void* crc_cls,
                                                       MHD_ContentReaderFreeCallback crfc) {
  HT_DL_CALL(g_mhd, MHD_create_response_from_callback, NULL, size, block_size, crc, crc_cls, crfc);
}
struct MHD_Response* MHD_create_response_from_buffer(size_t size, void* buffer, enum MHD_ResponseMemoryMode mode) {
  HT_DL_CALL(g_mhd, MHD_create_response_from_buffer, NULL, size, buffer, mode);
}
void MHD_destroy_response(struct MHD_Response* response) { HT_DL_CALL_VOID(g_mhd, MHD_destroy_response, response); }
enum MHD_Result MHD_add_response_header(struct MHD_Response* response, const char* header, const char* content) {
  HT_DL_CALL(g_mhd, MHD_add_response_header, MHD_NO, response, header, content);
}
