/* matio.c -- the libmatio functions the library calls (plugin/output's MAT
 * results, plugin/linear's linear model), as stubs that open libmatio at the
 * first MAT file (plugin/base/dl.c).  libmatio and its HDF5, curl and TLS
 * chain are 38 of the program's libraries: linked, every start of the
 * program loaded them.  Compiled into plugin/output's objects; a function
 * the library starts to call needs its stub here (the link fails without). */
#include <matio.h>

#include "ht_dl_call.h"
#include "hydrotherm/hydrotherm_results.h"

static ht_dl_lib g_matio = {.soname = HT_MATIO_SONAME, .feature = "writing or reading a MAT file"};

int ht_results_have_mat(void) { return ht_dl_open(&g_matio); }

mat_t* Mat_CreateVer(const char* matname, const char* hdr_str, enum mat_ft ver) {
  HT_DL_CALL(g_matio, Mat_CreateVer, NULL, matname, hdr_str, ver);
}
mat_t* Mat_Open(const char* matname, int mode) { HT_DL_CALL(g_matio, Mat_Open, NULL, matname, mode); }
int Mat_Close(mat_t* mat) { HT_DL_CALL(g_matio, Mat_Close, -1, mat); }
matvar_t* Mat_VarCreate(const char* name, enum matio_classes class_type, enum matio_types data_type, int rank,
                        size_t* dims, void* data, int opt) {
  HT_DL_CALL(g_matio, Mat_VarCreate, NULL, name, class_type, data_type, rank, dims, data, opt);
}
matvar_t* Mat_VarCreateStruct(const char* name, int rank, size_t* dims, const char** fields, unsigned nfields) {
  HT_DL_CALL(g_matio, Mat_VarCreateStruct, NULL, name, rank, dims, fields, nfields);
}
void Mat_VarFree(matvar_t* matvar) { HT_DL_CALL_VOID(g_matio, Mat_VarFree, matvar); }
unsigned Mat_VarGetNumberOfFields(matvar_t* matvar) { HT_DL_CALL(g_matio, Mat_VarGetNumberOfFields, 0, matvar); }
matvar_t* Mat_VarGetStructFieldByName(matvar_t* matvar, const char* field_name, size_t index) {
  HT_DL_CALL(g_matio, Mat_VarGetStructFieldByName, NULL, matvar, field_name, index);
}
matvar_t* Mat_VarReadNext(mat_t* mat) { HT_DL_CALL(g_matio, Mat_VarReadNext, NULL, mat); }
matvar_t* Mat_VarSetStructFieldByIndex(matvar_t* matvar, size_t field_index, size_t index, matvar_t* field) {
  HT_DL_CALL(g_matio, Mat_VarSetStructFieldByIndex, NULL, matvar, field_index, index, field);
}
int Mat_VarWrite(mat_t* mat, matvar_t* matvar, enum matio_compression compress) {
  HT_DL_CALL(g_matio, Mat_VarWrite, -1, mat, matvar, compress);
}
