# Local profile: snakemake --profile profiles/local results/report.html
cores: 2
printshellcmds: true
keep-going: true
rerun-incomplete: true
latency-wait: 5
