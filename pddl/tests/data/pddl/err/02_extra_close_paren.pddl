; expect: 5:1 expected end of input, found `)`
(define (domain blocks)
  (:requirements :strips)
  (:predicates (on ?x ?y) (clear ?x)))
)
