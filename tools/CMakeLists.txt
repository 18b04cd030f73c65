add_subdirectory(rigdecode)
add_subdirectory(rigsim)
