# In this process, clip after clip (the default).
name: local
