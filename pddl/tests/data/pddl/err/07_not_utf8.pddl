; expect: 3:19 invalid UTF-8 (byte 0xff)
(define (domain blocks)
  (:predicates (clÿear ?x)))
