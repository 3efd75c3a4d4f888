; expect: 4:14 `:derived` rule for undeclared predicate `above`
(define (domain blocks)
  (:predicates (on ?x ?y))
  (:derived (above ?x ?y) (on ?x ?y)))
