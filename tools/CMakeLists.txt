add_subdirectory(rigdecode)
add_subdirectory(rigsim)
add_subdirectory(rigreplay)
add_subdirectory(rigsaave)
