# ht_embed.cmake -- writes a C header with a file's bytes as an array.
#   cmake -DIN=page.html -DOUT=view_page.h -DNAME=k_view_page -P ht_embed.cmake
file(READ ${IN} _hex HEX)
string(LENGTH "${_hex}" _n)
math(EXPR _len "${_n} / 2")
string(REGEX REPLACE "([0-9a-f][0-9a-f])" "0x\\1," _arr "${_hex}")
string(REGEX REPLACE "((0x..,){24})" "\\1\n" _arr "${_arr}")
file(WRITE ${OUT}.tmp "/* generated from ${IN} by cmake/ht_embed.cmake */\nstatic const unsigned char ${NAME}[] = {\n${_arr}0x00};\nstatic const size_t ${NAME}_len = ${_len};\n")
file(COPY_FILE ${OUT}.tmp ${OUT} ONLY_IF_DIFFERENT)
file(REMOVE ${OUT}.tmp)
