; expect: 4:1 expected `(`, found end of input
; nothing but comments

