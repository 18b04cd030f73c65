add_subdirectory(rigdecode)
