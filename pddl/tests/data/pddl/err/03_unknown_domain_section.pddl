; expect: 4:4 expected a domain section
(define (domain blocks)
  (:requirements :strips)
  (:predicate (on ?x ?y) (clear ?x)))
