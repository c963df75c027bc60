# client: see issue; targets added when the folder has sources.
