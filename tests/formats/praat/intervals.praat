# Praat's own reading of a TextGrid, for tests/formats/test_praat_textgrid.cpp:
#   praat_nogui --run intervals.praat IN.TextGrid TIER OUT.txt LONG.TextGrid SHORT.TextGrid
# writes to OUT.txt one line per interval of tier TIER: start <tab> end <tab> label (times with 9 decimals),
# and saves the TextGrid again in the long (text) and short text forms.
form Intervals
  sentence input
  sentence tier_name
  sentence output
  sentence long_output
  sentence short_output
endform
grid = Read from file: input$
tiers = Get number of tiers
tier = 0
for i to tiers
  name$ = Get tier name: i
  if name$ = tier_name$
    tier = i
  endif
endfor
if tier = 0
  exitScript: "no tier ", tier_name$
endif
intervals = Get number of intervals: tier
writeFile: output$, ""
for k to intervals
  start = Get start time of interval: tier, k
  end = Get end time of interval: tier, k
  label$ = Get label of interval: tier, k
  appendFileLine: output$, fixed$(start, 9), tab$, fixed$(end, 9), tab$, label$
endfor
Save as text file: long_output$
Save as short text file: short_output$
