/* ht_yaml.h -- the scenario loader's YAML pieces, shared with the other YAML
 * files of the library (a calibration's targets file, plugin/calib).
 *
 * Internal to the library.  The messages are those of a bad scenario: one
 * line "FILE:LINE: key 'KEY': what, expected what"; every function returns
 * HT_OK or the code of ht_config_load_yaml (HT_EFILE unreadable, HT_EPARSE
 * bad contents).
 */
#ifndef HT_YAML_H
#define HT_YAML_H

#include <stddef.h>
#include <yaml.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Reads path (at most HT_YAML_MAX_BYTES), refuses it when nested too deep or
 * with too many anchors or aliases, and parses its one YAML document into
 * *doc (yaml_document_delete it after HT_OK).  A second document is refused. */
int ht_yaml_load_file(const char* path, yaml_document_t* doc, char* err, size_t errlen);

/* "PATH:LINE: key 'KEY': message" (no key: "PATH:LINE: message") in err, on
 * one line; returns HT_EPARSE. */
int ht_yaml_error(const char* path, const yaml_node_t* at, const char* key, char* err,
                  size_t errlen, const char* fmt, ...) __attribute__((format(printf, 6, 7)));

/* The text of a scalar node, or NULL; "a mapping" / "a list" / "a scalar". */
const char* ht_yaml_scalar(const yaml_node_t* n);
const char* ht_yaml_kind(const yaml_node_t* n);

/* A plain number (finite, nothing after it); 0 on success. */
int ht_yaml_number(const char* text, double* out);

/* "unknown key: did you mean ...?" for a key that is not in the table
 * (extra: the other names accepted there, ending in " or ", or NULL). */
int ht_yaml_unknown_key(const char* path, const yaml_node_t* at, const char* key,
                        const char* extra, char* err, size_t errlen);

#ifdef __cplusplus
}
#endif
#endif
