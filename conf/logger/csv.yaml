backend: csv
progress: true
