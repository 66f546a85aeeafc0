backend: none
progress: false
