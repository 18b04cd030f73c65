# rigreplay: packet-replay fakes of the RS-16, MTi-30 and VN-100 (docs/rigreplay.md). The
# device logic is common/emulate (no I/O); this folder is the edge: files, ptys, sockets,
# the event loop. The transports are rigd's own drivers (rigd_core).
add_executable(rigreplay main.cpp lines.cpp replay.cpp)
target_link_libraries(rigreplay PRIVATE rigd_core tumble_emulate tumble_cli)
tumble_set_warnings(rigreplay)
tumble_apply_sanitizers(rigreplay)
